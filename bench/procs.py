"""Child processes of the bench: ROS environment, measured runs, clean ends.

Every child runs with loopback discovery and a domain of its own (:func:`ros_env`), is waited
for with a deadline, and is killed if it overruns (:class:`Children` ends what it started).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from chatter_monitor.bag.live import stop_process

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

__all__ = ["Children", "Measured", "proc_cpu_s", "proc_rss_kb", "ros_env", "run_measured"]

_CLK_TCK = os.sysconf("SC_CLK_TCK")


def ros_env(domain_id: int | None = None) -> dict[str, str]:
    """The environment of a bench child: loopback discovery, its own domain, the venv's RMW."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # let the wheels set up their own
    env.pop("ROS_STATIC_PEERS", None)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    else:
        env.setdefault("ROS_DOMAIN_ID", "0")
    repo = str(Path(__file__).resolve().parents[1])  # `python -m bench.<module>` from anywhere
    env["PYTHONPATH"] = ":".join([repo, *[p for p in env.get("PYTHONPATH", "").split(":") if p]])
    venv = str(Path(sys.executable).absolute().parent.parent)  # the ament prefix (Makefile)
    paths = [p for p in env.get("AMENT_PREFIX_PATH", "").split(":") if p]
    if venv not in paths:
        env["AMENT_PREFIX_PATH"] = ":".join([venv, *paths])
    return env


@dataclass(frozen=True)
class Measured:
    """A finished child: exit status, wall time, resources and output."""

    returncode: int
    wall_s: float
    user_s: float
    system_s: float
    max_rss_kb: int
    """peak resident set of the command: its VmHWM, polled from /proc while it runs
    (``ru_maxrss`` carries the forking parent's resident set over the exec)"""
    stdout: str
    stderr: str
    tree_peak_kb: int = 0
    """the sum of the peak resident sets (VmHWM) of the command and of every process it
    started: an upper bound of their peak together (pages both map count twice)"""


def run_measured(cmd: Sequence[str], *, env: Mapping[str, str] | None = None,
                 timeout_s: float = 600.0, cwd: str | Path | None = None) -> Measured:
    """Run ``cmd`` to the end (killed past ``timeout_s``: TimeoutError) and measure it."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(list(cmd), stdout=out, stderr=err, env=dict(env or os.environ),
                                cwd=cwd, stdin=subprocess.DEVNULL)
        hwm = 0
        peaks: dict[int, int] = {}  # the processes it started: each one's VmHWM
        polls = 0
        try:
            while True:
                with contextlib.suppress(OSError, ValueError):
                    hwm = max(hwm, _vm_kb(proc.pid, "VmHWM:"))
                if polls % _TREE_EVERY == 0:  # the scan costs more: a tenth as often
                    _descendant_peaks(proc.pid, peaks)
                polls += 1
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    break
                if time.perf_counter() - t0 > timeout_s:
                    raise TimeoutError(f"{cmd[0]} ... did not finish within {timeout_s:.0f} s")
                time.sleep(0.02)
        except BaseException:
            proc.kill()
            with contextlib.suppress(ChildProcessError):
                os.waitpid(proc.pid, 0)
            proc.returncode = -9
            raise
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Measured(proc.returncode, wall, usage.ru_utime, usage.ru_stime,
                        hwm, out.read(), err.read(), hwm + sum(peaks.values()))


def proc_cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a live process has used, from /proc/<pid>/stat."""
    text = Path(f"/proc/{pid}/stat").read_text()
    fields = text[text.rindex(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / _CLK_TCK  # utime, stime (fields 14, 15)


_TREE_EVERY = 10  # polls (of 20 ms) between looks for the processes a command started


def _descendants(pid: int) -> list[int]:
    """The processes ``pid`` started, and theirs (from /proc/<pid>/task/*/children)."""
    out: list[int] = []
    todo = [pid]
    while todo:
        parent = todo.pop()
        for children in Path(f"/proc/{parent}/task").glob("*/children"):
            with contextlib.suppress(OSError):
                kids = [int(k) for k in children.read_text().split()]
                out += kids
                todo += kids
    return out


def _descendant_peaks(pid: int, peaks: dict[int, int]) -> None:
    """Note the VmHWM of each process ``pid`` started (the largest seen for each)."""
    for p in _descendants(pid):
        with contextlib.suppress(OSError, ValueError):
            peaks[p] = max(peaks.get(p, 0), _vm_kb(p, "VmHWM:"))


def _vm_kb(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key):
            return int(line.split()[1])
    raise ValueError(f"no {key} for pid {pid}")


def proc_rss_kb(pid: int) -> int:
    """A live process's resident set (VmRSS, kB)."""
    return _vm_kb(pid, "VmRSS:")


class Children:
    """The long-running processes of one measurement, ended (SIGINT, SIGKILL) on exit."""

    def __init__(self, log_dir: Path, grace_s: float = 10.0) -> None:
        self.log_dir = log_dir
        self.grace_s = grace_s
        self.procs: list[subprocess.Popen[Any]] = []
        self._files: list[IO[Any]] = []

    def __enter__(self) -> Children:
        return self

    def __exit__(self, *exc: object) -> None:
        """End every process started (SIGINT, SIGKILL past ``grace_s``), close the logs."""
        for proc in reversed(self.procs):
            with contextlib.suppress(Exception):
                stop_process(proc, self.grace_s)
        for f in self._files:
            with contextlib.suppress(Exception):
                f.close()

    def start(self, name: str, cmd: Sequence[str], env: Mapping[str, str],
              lines: bool = False) -> subprocess.Popen[Any]:
        """Start ``cmd`` (stderr, and stdout unless ``lines``, to ``<log_dir>/<name>.log``)."""
        log = (self.log_dir / f"{name}.log").open("w")
        self._files.append(log)
        proc = subprocess.Popen(list(cmd), env=dict(env), stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE if lines else log, stderr=log,
                                text=True, bufsize=1)
        self.procs.append(proc)
        if proc.stdout is not None:
            self._files.append(proc.stdout)
        return proc
