"""`edt launch`'s processes: the nodes' command lines and environment, start, respawn, stop.

Each node runs in its own session (its signals reach everything it started) with
``PR_SET_PDEATHSIG = SIGTERM`` (it dies with the launcher, even one killed by SIGKILL).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from edt_tether.contract import (
    CLOCK_TOPIC,
    clock_topic,
    normalize_namespace,
    resolve,
)
from edt_tether.tools.faults import InjectFault

#: ``--ros-args`` of a node the launcher manages: it waits for the lifecycle transitions.
MANAGED_ARGS = ("-p", "autostart:=false")


AUTOSTART_ARG = "autostart:=true"


_PR_SET_PDEATHSIG = 1


try:
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # not Linux: children are only stopped by stop_nodes()
    _PRCTL = None


@dataclass
class NodeProcess:
    """A node started by :func:`start_nodes`."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    command: list[str] = field(default_factory=list)
    respawns: int = 0

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def log_tail(self, lines: int = 5) -> str:
        """The last ``lines`` lines of the node's output (for error messages)."""
        try:
            text = self.log_path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
        return "\n".join(text.strip().splitlines()[-lines:])


#: Fast DDS profile of the launcher's processes.
#:
#: Participant: 20 initial announcements 0.1 s apart (Fast DDS: 5) and one a second after that
#: (Fast DDS: every 3 s). Measured: with the defaults a node whose first announcements the
#: others missed was found only at the next periodic one, and the three lifecycle services
#: were all discoverable 3.5-4.3 s after the processes started (startup_s 4.6-4.8 s); with
#: this profile 1.1-1.5 s (startup_s 1.8-2.1 s).
#:
#: Writers: a heartbeat every 0.1 s while a sample is unacknowledged (Fast DDS: 3 s). A sample
#: dropped in a reader's full shared-memory port (a reader process without CPU for a moment)
#: is resent only after the writer's next heartbeat, and the reader holds the writer's later
#: samples back until then; with 3 s a loaded launcher's observer got the last ~30 steps of a
#: run 0.5-1.8 s late, and a loop writer (1000 samples of history) can have dropped the sample
#: from its history before it is asked for it: lost for good. Measured with the launcher's
#: process stopped for 1 s mid-run: late samples at the end of 3 of 6 runs with the default, 0
#: of 8 with 0.1 s (gaps refilled within 0.07 s). Heartbeats go out only while samples are
#: unacknowledged, so an idle writer sends none.
DISCOVERY_PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


DISCOVERY_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="edt_launch_discovery" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>20</count>
            <period><nanosec>100000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="edt_launch_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
"""


def discovery_profile(directory: str | os.PathLike) -> Path:
    """:data:`DISCOVERY_PROFILE` written to ``directory``; its path."""
    path = Path(directory) / "fastdds_discovery.xml"
    path.write_text(DISCOVERY_PROFILE, encoding="utf-8")
    return path


def ros_environment(domain_id: int | None = None, log_dir: str | os.PathLike | None = None,
                    base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of the nodes: ``base`` (default ``os.environ``) with the run's settings.

    ``ROS_DOMAIN_ID`` is ``domain_id`` if given, else the environment's own; discovery stays on
    localhost unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is already set; ``ROS_LOG_DIR`` is
    ``log_dir`` if given, and then, unless the environment names a Fast DDS profile of its own,
    the nodes get :data:`DISCOVERY_PROFILE` (written there).
    """
    env = dict(os.environ if base is None else base)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if log_dir is not None:
        env["ROS_LOG_DIR"] = str(log_dir)
        if not env.get(DISCOVERY_PROFILE_VARIABLE):
            env[DISCOVERY_PROFILE_VARIABLE] = str(discovery_profile(log_dir))
    return env


def node_command(node_name: str, params_file: str | os.PathLike | None = None,
                 extra_args: Sequence[str] = (), namespace: str = "/") -> list[str]:
    """The command line of a node: the venv's console script, else ``python -m``; in
    ``namespace`` (``-r __ns:=``) unless that is the root."""
    script = Path(sys.executable).parent / node_name
    command = [str(script)] if script.exists() else [sys.executable, "-m", f"edt_tether.nodes.{node_name}"]
    namespace = normalize_namespace(namespace)
    # the run's own sim time: /clock of a namespaced run is /<ns>/clock (contract.clock_topic)
    ros_args = (["-r", f"__ns:={namespace}", "-r", f"{CLOCK_TOPIC}:={clock_topic(namespace)}"]
                if namespace != "/" else [])
    ros_args += ["--params-file", str(params_file)] if params_file is not None else []
    ros_args += list(extra_args)
    return command + (["--ros-args", *ros_args] if ros_args else [])


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL (Linux)."""
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, signal.SIGTERM)


def start_node(node_name: str, params_file: str | os.PathLike | None, env: Mapping[str, str],
               log_dir: str | os.PathLike, extra_args: Sequence[str] = (), namespace: str = "/"
               ) -> NodeProcess:
    """Start one node; its stdout and stderr go to ``<log_dir>/<node>.log``."""
    return start_process(node_name, node_command(node_name, params_file, extra_args, namespace), env, log_dir)


def start_process(name: str, command: Sequence[str], env: Mapping[str, str], log_dir: str | os.PathLike,
                  log_name: str | None = None) -> NodeProcess:
    """Start ``command`` as ``name``; its stdout and stderr go to ``<log_dir>/<log_name or name>.log``."""
    log_path = Path(log_dir) / f"{log_name or name}.log"
    with open(log_path, "wb") as log:
        popen = subprocess.Popen(list(command), env=dict(env), stdin=subprocess.DEVNULL, stdout=log,
                                 stderr=subprocess.STDOUT, start_new_session=True,
                                 preexec_fn=_die_with_parent)
    return NodeProcess(name, popen, log_path, list(command))


def respawn(process: NodeProcess, env: Mapping[str, str], log_dir: str | os.PathLike) -> NodeProcess:
    """The same command again, but starting by itself (``autostart: true``: it joins the running
    loop without a manager); the new output goes to ``<name>.respawn<N>.log``."""
    count = process.respawns + 1
    command = [AUTOSTART_ARG if arg == MANAGED_ARGS[1] else arg for arg in process.command]
    new = start_process(process.name, command, env, log_dir, f"{process.name}.respawn{count}")
    new.respawns = count
    return new


def start_nodes(params_files: Mapping[str, str | os.PathLike], env: Mapping[str, str],
                log_dir: str | os.PathLike, extra_args: Mapping[str, Sequence[str]] | None = None,
                namespace: str = "/") -> list[NodeProcess]:
    """Start every node of ``params_files`` (node name -> parameter file), each with its
    ``extra_args`` (``--ros-args`` arguments such as remaps)."""
    processes: list[NodeProcess] = []
    try:
        for node_name, path in params_files.items():
            processes.append(start_node(node_name, path, env, log_dir, (extra_args or {}).get(node_name, ()),
                                        namespace))
    except BaseException:
        stop_nodes(processes)
        raise
    return processes


def stop_nodes(processes: Sequence[NodeProcess], sigint_timeout_s: float = 5.0,
               sigterm_timeout_s: float = 3.0) -> dict[str, int | None]:
    """Stop every process: SIGINT, then SIGTERM, then SIGKILL; returns name -> exit status.

    Each signal goes to the node's own session (it was started with ``start_new_session``), so
    nothing it started survives either. Safe to call twice.
    """
    for sig, timeout_s in ((signal.SIGINT, sigint_timeout_s), (signal.SIGTERM, sigterm_timeout_s),
                           (signal.SIGKILL, 5.0)):
        running = [p for p in processes if p.returncode is None]
        if not running:
            break
        for process in running:
            try:
                os.killpg(process.popen.pid, sig)
                # a stopped node (SIGSTOP) handles the signal only once continued
                os.killpg(process.popen.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout_s
        for process in running:
            try:
                process.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    return {p.name: p.returncode for p in processes}


def stopped_processes(processes: Sequence[NodeProcess]) -> list[NodeProcess]:
    """The processes in state T (stopped, e.g. by SIGSTOP), from /proc (Linux; else none)."""
    stopped = []
    for process in processes:
        try:
            with open(f"/proc/{process.popen.pid}/stat", "rb") as handle:
                state = handle.read().rsplit(b")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state in (b"T", b"t"):
            stopped.append(process)
    return stopped


def start_injector(fault: InjectFault, env: Mapping[str, str], log_dir: str | os.PathLike,
                   observers: int = 0, namespace: str = "/") -> NodeProcess:
    """``edt inject`` for ``fault``, in its own namespace under the run's, parameters from
    ``inject_<topic>.params.yaml`` (``observers``: see :meth:`InjectFault.node_parameters`)."""
    from edt_tether.nodes.params import nest

    name = "inject_" + fault.topic.removeprefix("edt/").replace("/", "_")
    path = Path(log_dir) / f"{name}.params.yaml"
    values = fault.node_parameters(observers)
    values.update(input_topic=resolve(values["input_topic"], namespace),
                  output_topic=resolve(values["output_topic"], namespace))
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": nest(values)}}, sort_keys=False),
                    encoding="utf-8")
    command = [sys.executable, "-m", "edt_tether.tools.inject", "--ros-args", "-r",
               f"__ns:={resolve(fault.namespace, namespace)}", "-r",
               f"{CLOCK_TOPIC}:={clock_topic(namespace)}", "--params-file", str(path)]
    return start_process(f"{name} (edt inject on {fault.topic})", command, env, log_dir, name)


def _tail(process: NodeProcess) -> str:
    tail = process.log_tail(3).replace("\n", " | ")
    return f": {tail}" if tail else ""


def _status_text(code: int) -> str:
    """``status 2`` or ``signal 9 (SIGKILL)`` for a Popen return code."""
    if code >= 0:
        return f"status {code}"
    try:
        return f"signal {-code} ({signal.Signals(-code).name})"
    except ValueError:
        return f"signal {-code}"
