"""`edt plot FILE.mcap`: x_A, y_A, Res and tension vs sim time from a recording, as PNG.

Reads a rosbag2-compatible MCAP (profile ros2, ros2msg schemas, cdr messages: what
``edt record`` and ``ros2 bag record -s mcap`` write) with the ``mcap`` reader and the
``mcap_ros2`` decoder, so the schemas come from the file and no ROS message package is
needed. Topics used:

- /edt/tether_state: x_A, y_A, tension, Res_total (what the plant integrated with);
- /edt/actuator_state: Res_u applied;
- /edt/resistance_command: Res_u commanded (the controller's command after its 0-ohm floor).

The time axis is each message's header stamp, the sim time of its step. The file is read
linearly, not through its index, so that a recording whose writer was killed (no summary, a
cut last chunk) still plots up to its last complete chunk; the command then says so.
"""

from __future__ import annotations

import argparse
import struct
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from edt_tether.contract import ACTUATOR_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, TETHER_STATE_TOPIC

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
#: Topic (relative: found in whatever namespace the run had) -> fields read from it (besides
#: header.stamp).
TOPIC_FIELDS = {
    TETHER_STATE_TOPIC: ("x_m", "y_m", "tension_n", "res_total_ohm"),
    ACTUATOR_STATE_TOPIC: ("res_u_applied_ohm",),
    RESISTANCE_COMMAND_TOPIC: ("res_u_ohm",),
}


class PlotError(Exception):
    """The recording cannot be plotted; ``exit_code`` is what ``edt plot`` exits with."""

    def __init__(self, message: str, exit_code: int = EXIT_FAILED) -> None:
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class TopicSeries:
    """One topic's samples in file order: sim time (s) and each field's values."""

    time_s: np.ndarray
    fields: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.time_s)


@dataclass
class RecordingSeries:
    """What :func:`plot_recording` drew, by topic; ``truncated`` says why reading stopped early."""

    topics: dict[str, TopicSeries]
    truncated: str | None = None

    @property
    def states(self) -> TopicSeries:
        return self.topics[TETHER_STATE_TOPIC]

    @property
    def applied(self) -> TopicSeries:
        return self.topics[ACTUATOR_STATE_TOPIC]

    @property
    def commands(self) -> TopicSeries:
        return self.topics[RESISTANCE_COMMAND_TOPIC]


def _stamp_s(msg: Any) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


class _Matching:
    """A topic filter for the MCAP reader (it asks ``topic in topics``)."""

    def __init__(self, match: Any) -> None:
        self._match = match

    def __contains__(self, topic: object) -> bool:
        return isinstance(topic, str) and self._match(topic) is not None

    def __iter__(self):  # the reader iterates only a summary's channels; none here
        return iter(())


def read_recording(path: str | Path) -> RecordingSeries:
    """The samples of :data:`TOPIC_FIELDS` in the MCAP file (or bag directory) ``path``, file order.

    The topics are found in the namespace of the first loop topic of the file (``/edt/...`` of
    a plain run, ``/tether_b/edt/...`` of ``edt launch --namespace tether_b``)."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    from edt_tether.tools.record import RecordError, bag_file

    path = Path(path)
    if path.is_dir():
        try:
            path = bag_file(path)
        except RecordError as error:
            raise PlotError(str(error), EXIT_USAGE) from None
    if not path.is_file():
        raise PlotError(f"{path}: no such file", EXIT_USAGE)
    columns: dict[str, list[list[float]]] = {topic: [] for topic in TOPIC_FIELDS}
    truncated = None
    namespace: list[str] = []

    def wanted(topic: str) -> str | None:
        """The relative loop topic of a channel in the file's namespace, else None."""
        for name in TOPIC_FIELDS:
            if topic.endswith("/" + name):
                prefix = topic[:-len(name)]
                if not namespace:
                    namespace.append(prefix)
                return name if prefix == namespace[0] else None
        return None

    with open(path, "rb") as stream:
        reader = NonSeekingReader(stream, decoder_factories=[DecoderFactory()])
        try:
            for _schema, channel, _message, msg in reader.iter_decoded_messages(
                    topics=_Matching(wanted), log_time_order=False):
                key = wanted(channel.topic)
                names = TOPIC_FIELDS[key]
                columns[key].append([_stamp_s(msg), *(getattr(msg, name) for name in names)])
        except (McapError, struct.error) as error:  # the reader's two ways of meeting a cut file
            if not any(columns.values()):
                raise PlotError(f"{path} is not a readable MCAP file: {error}") from None
            truncated = f"{type(error).__name__}: {error}"
    if not columns[TETHER_STATE_TOPIC]:
        raise PlotError(f"{path} holds no /{TETHER_STATE_TOPIC} message")
    topics = {}
    for topic, rows in columns.items():
        table = np.asarray(rows, dtype=float).reshape(len(rows), 1 + len(TOPIC_FIELDS[topic]))
        topics[topic] = TopicSeries(table[:, 0], dict(zip(TOPIC_FIELDS[topic], table[:, 1:].T, strict=True)))
    return RecordingSeries(topics, truncated)


def plot_recording(path: str | Path, out: str | Path) -> RecordingSeries:
    """Draw x_A, y_A, Res and tension of the recording ``path`` to the PNG ``out``; return the data."""
    series = read_recording(path)
    title = (f"{Path(path).name}: {len(series.states)} states, {len(series.applied)} actuator states, "
             f"{len(series.commands)} commands" + (" (recording cut short)" if series.truncated else ""))
    _draw(series, title, Path(out))
    return series


def _draw(series: RecordingSeries, title: str, out: Path) -> Path:
    from edt_tether.analysis.figures import _figure, _save, _styled

    @_styled
    def draw() -> Path:
        fig = _figure(7.0, 8.0)
        ax_x, ax_y, ax_r, ax_t = fig.subplots(4, 1, sharex=True)
        t_ks = series.states.time_s / 1000.0
        ax_x.plot(t_ks, series.states.fields["x_m"], lw=1.3)
        ax_y.plot(t_ks, series.states.fields["y_m"], lw=1.3)
        ax_r.plot(t_ks, series.states.fields["res_total_ohm"], lw=1.3, label="Res_total (plant)")
        for part, field, label, style in ((series.applied, "res_u_applied_ohm", "Res_u applied", "-"),
                                          (series.commands, "res_u_ohm", "Res_u commanded", "--")):
            if len(part):
                ax_r.plot(part.time_s / 1000.0, part.fields[field], style, lw=1.0, label=label)
        # An open-circuit command (1e6 ohm, the FL law's "no tension wanted") would flatten the
        # axis: the scale follows what the plant integrated, and higher commands run off it.
        top = float(np.percentile(series.states.fields["res_total_ohm"], 99.5))
        ax_r.set_ylim(0.0, 1.15 * top if top > 0.0 else 1.0)
        ax_t.plot(t_ks, series.states.fields["tension_n"], lw=1.3, color="tab:purple")
        ax_x.set_ylabel("$x_A$ (m)")
        ax_y.set_ylabel("$y_A$ (m)")
        ax_r.set_ylabel("Res (ohm)")
        ax_t.set_ylabel("tension (N)")
        ax_t.set_xlabel("sim time (ks)")
        ax_r.legend(loc="best")
        ax_x.set_title(title, fontsize=8)
        return _save(fig, out)

    return draw()


def build_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser

    parser = _Parser(prog="edt plot", description="Plot x_A, y_A, Res and tension vs sim time from an "
                     "MCAP recording (edt record, ros2 bag record -s mcap) to PNG.")
    parser.add_argument("recording", metavar="FILE.mcap", help="an MCAP file, or a bag directory "
                        "(edt record -o DIR, ros2 bag record) of one")
    parser.add_argument("--out", metavar="FILE.png", help="output image (default: FILE.png beside the "
                        "recording)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out) if args.out else Path(args.recording).with_suffix(".png")
    try:
        series = plot_recording(args.recording, out)
    except PlotError as error:
        print(f"edt plot: error: {error}", file=sys.stderr)
        return error.exit_code
    if series.truncated:
        print(f"edt plot: warning: the recording ends early ({series.truncated}); plotted what was "
              "complete", file=sys.stderr)
    print(f"wrote {out} ({len(series.states)} states, {len(series.applied)} actuator states, "
          f"{len(series.commands)} commands)")
    return EXIT_OK
