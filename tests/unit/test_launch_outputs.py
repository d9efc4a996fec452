"""edt launch's output files: a file that cannot be written at the end is named in one line and
the others are still written (the summary is printed before, with --json: nothing is lost)."""

from __future__ import annotations

import argparse
import json
from types import SimpleNamespace

from edt_tether.tools.launch_cli import _write_outputs


def test_a_summary_that_cannot_be_written_is_named_and_the_csv_is_still_written(tmp_path) -> None:
    written_csv = []
    outcome = SimpleNamespace(summary={"ok": True, "steps": 3},
                              result=SimpleNamespace(time_s=[0.0], write_csv=written_csv.append))
    blocked = tmp_path / "summary.json"
    blocked.mkdir()  # a directory where the file should go: the write fails at the end
    args = argparse.Namespace(summary=str(blocked), csv=str(tmp_path / "run.csv"), plot=None)
    written, errors = _write_outputs(args, outcome)
    assert written == [str(tmp_path / "run.csv")] and written_csv == [str(tmp_path / "run.csv")]
    assert errors == [f"argument --summary: could not write {blocked}: Is a directory"]


def test_every_output_written_when_it_can_be(tmp_path) -> None:
    outcome = SimpleNamespace(summary={"ok": True, "steps": 3},
                              result=SimpleNamespace(time_s=[0.0], write_csv=lambda path: None))
    args = argparse.Namespace(summary=str(tmp_path / "s.json"), csv=None, plot=None)
    assert _write_outputs(args, outcome) == ([str(tmp_path / "s.json")], [])
    assert json.loads((tmp_path / "s.json").read_text(encoding="utf-8")) == {"ok": True, "steps": 3}
