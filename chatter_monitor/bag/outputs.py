"""The report folder's files: written under temporary names, renamed into place when whole.

:class:`ReportFiles` (docs/offline_analysis.md, "Writing the report"); :func:`check_outputs`
refuses report folders that would overwrite an input bag.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from chatter_monitor.bag.errors import BagInputError

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

__all__ = ["OUTPUT_NAMES", "RESULTS_DIR", "SUMMARY", "TEMP_PREFIX", "ReportFiles",
           "check_outputs", "write_atomic"]

SUMMARY = "summary.json"
RESULTS_DIR = "results"
OUTPUT_NAMES = (SUMMARY, "timeline.csv", "modes.png", "critical_speed.png",
                "observed_chatter.png", "observed_mode.png", "motorcycle_parameters.yaml",
                RESULTS_DIR)
"""Every file (and the results folder) a report folder can hold."""
TEMP_PREFIX = ".chatter_analyze-partial-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        pass
    return True


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed over it."""
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


class ReportFiles:
    """A report folder being written; see the module."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        # the folders this run creates, deepest first: removed again if it writes no report
        self._created = [p for p in (out_dir, *out_dir.parents) if not p.exists()]
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise BagInputError(f"{out_dir}: cannot create the report folder: {err}") from err
        for name in OUTPUT_NAMES:
            have = out_dir / name
            if name == RESULTS_DIR:
                if have.exists() and not (have / "metadata.yaml").is_file():
                    raise BagInputError(f"{have} exists and is not a results bag: not "
                                        "overwriting it")
            elif have.is_dir():
                raise BagInputError(f"{have} is a folder: not overwriting it")
        for old in out_dir.glob(f"{TEMP_PREFIX}*"):  # left by a killed run
            pid = old.name[len(TEMP_PREFIX):]
            if not (pid.isdigit() and _alive(int(pid))):
                _remove(old)
        self.tmp = out_dir / f"{TEMP_PREFIX}{os.getpid()}"
        _remove(self.tmp)
        self.tmp.mkdir()
        self._done = False

    def path(self, name: str) -> Path:
        """Where to write output ``name`` until it is committed."""
        return self.tmp / name

    def commit(self, names: Iterable[str]) -> None:
        """Move the outputs written (``names``) into place, removing the previous run's others."""
        names = list(names)
        _remove(self.out_dir / SUMMARY)
        for name in OUTPUT_NAMES:
            if name == SUMMARY:
                continue
            target = self.out_dir / name
            if name in names:
                src = self.tmp / name
                if src.is_dir() and target.exists():  # a folder is not replaced: moved aside
                    os.replace(target, self.tmp / f"{name}.previous")
                os.replace(src, target)
            else:
                _remove(target)
        if SUMMARY in names:
            os.replace(self.tmp / SUMMARY, self.out_dir / SUMMARY)
        self.abort()

    def abort(self) -> None:
        """Remove the temporary folder and whatever is in it (idempotent)."""
        if not self._done:
            self._done = True
            _remove(self.tmp)

    def discard(self) -> None:
        """No report: :meth:`abort`, and remove the folders this run created (left empty)."""
        self.abort()
        for folder in self._created:
            try:
                folder.rmdir()
            except OSError:  # not empty (another run writes there), or gone
                return


def check_outputs(bags: Sequence[Path], out_dirs: Sequence[Path],
                  extra: Sequence[Path] = ()) -> None:
    """BagInputError if a report would be written into, or over, any input bag.

    Also refused: two bags reported into the same folder. ``extra``: more outputs
    (sessions.csv). Paths are compared resolved (symbolic links followed).
    """
    bags_r = [Path(b).resolve() for b in bags]
    dirs_r = [Path(d).resolve() for d in out_dirs]
    seen: dict[Path, Path] = {}
    for bag, d in zip(bags, dirs_r, strict=True):
        if d in seen:
            raise BagInputError(f"{seen[d]} and {bag} would both be reported into {d}: give "
                                "each bag its own --out")
        seen[d] = Path(bag)
    outputs = [(d, d / n) for d in dirs_r for n in (*OUTPUT_NAMES, f"{TEMP_PREFIX}*")]
    outputs += [(p.resolve().parent, p.resolve()) for p in extra]
    for bag, bag_r in zip(bags, bags_r, strict=True):
        folder = bag_r if bag_r.is_dir() else None
        for d in dirs_r:
            if folder is not None and d.is_relative_to(folder):
                raise BagInputError(
                    f"--out {d} is {'the input bag' if d == folder else 'inside the input bag'}"
                    f" {bag}: its report would be written into the bag. Choose a folder "
                    "outside it")
            if d == bag_r:
                raise BagInputError(f"--out {d} is the input bag {bag}: the report would "
                                    "overwrite it. Choose another folder")
        for d, out in outputs:
            hit = (bag_r.parent == d and bag_r.name.startswith(TEMP_PREFIX)) if (
                out.name.endswith("*")) else bag_r.is_relative_to(out)
            if hit:
                raise BagInputError(f"--out {d}: the report's {out.name} would overwrite the "
                                    f"input bag {bag}. Choose another folder")
