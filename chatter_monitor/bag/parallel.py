"""Several bags at once: one process per bag (concurrent.futures), one progress bar.

A stop request reaches the workers as a signal: their own (a Ctrl-C reaches the whole process
group), or the one each sends itself when the parent sets its event (a signal sent to the
parent alone, :func:`interrupt.install_in_worker`); the bags not started yet are not
analysed. Each bag's stages are shown (a line each on a log, the bar's postfix on a terminal).
"""

from __future__ import annotations

import csv
import io
import multiprocessing
import os
import queue
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from chatter_monitor.bag import interrupt
from chatter_monitor.bag.end_to_end import BagOutcome, analyse_bag
from chatter_monitor.bag.errors import EXIT_BAD_INPUT, BagError, BagInputError
from chatter_monitor.bag.outputs import write_atomic
from chatter_monitor.bag.reader import BagReader

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from chatter_monitor.bag.pipeline import AnalysisSettings

__all__ = ["COMBINED_COLUMNS", "analyse_bags", "combined_table", "write_combined"]

COMBINED_COLUMNS = ("bag", "exit", "duration_s", "cycles", "predicted_onset_s",
                    "observed_onset_s", "lead_time_s", "first_warn_s", "min_speed_margin",
                    "max_real_part", "verdict", "wall_time_s")
"""Columns of the combined table (sessions.csv)."""


def _message_count(bag: Path) -> int:
    try:
        with BagReader(bag) as reader:
            return reader.info.message_count
    except BagError:  # reported when the bag itself is analysed
        return 0


def _worker(bag: str, out_dir: str, settings: AnalysisSettings, progress_queue: Any
            ) -> BagOutcome:
    last = [0]

    def report(n: int) -> None:
        progress_queue.put(n - last[0])
        last[0] = n

    def stage(name: str) -> None:
        progress_queue.put((Path(bag).name, name))

    return analyse_bag(bag, out_dir, settings, progress=report, stop=interrupt.requested,
                       stage=stage)


def _ignore_signals() -> None:
    for s in interrupt.SIGNALS:
        signal.signal(s, signal.SIG_IGN)


def _interrupted(bag: Path, out_dir: Path) -> BagOutcome:
    return BagOutcome(str(bag), str(out_dir), interrupt.exit_status(
        interrupt.requested() or signal.SIGINT), "not analysed: the run was interrupted first",
        interrupted=True)


def analyse_bags(
    bags: Sequence[Path],
    out_dirs: Sequence[Path],
    settings: AnalysisSettings,
    *,
    jobs: int | None = None,
    show_progress: bool | None = None,
    on_done: Callable[[BagOutcome], None] | None = None,
) -> list[BagOutcome]:
    """Analyse each bag into its folder, several at once in worker processes (one: here)."""
    counts = [_message_count(b) for b in bags]
    bar = tqdm(total=sum(counts), desc="chatter_analyze", unit="msg", unit_scale=True,
               dynamic_ncols=True, leave=False, file=sys.stderr,
               disable=not (sys.stderr.isatty() if show_progress is None else show_progress))
    jobs = max(1, min(len(bags), jobs or os.cpu_count() or 1))
    outcomes: list[BagOutcome | None] = [None] * len(bags)

    def stage(bag: str, name: str) -> None:
        if bar.disable:  # a line a stage on a log; on a terminal, the bar says it
            print(f"chatter_analyze: {bag}: {name}", file=sys.stderr, flush=True)
        else:
            bar.set_postfix_str(f"{bag}: {name}")

    def done(i: int, outcome: BagOutcome) -> None:
        outcomes[i] = outcome
        if on_done is not None:
            with tqdm.external_write_mode(file=sys.stdout):
                on_done(outcome)

    try:
        if jobs == 1:
            for i, (bag, out) in enumerate(zip(bags, out_dirs, strict=True)):
                if interrupt.requested():
                    outcomes[i] = _interrupted(bag, out)
                    continue
                before = sum(counts[:i])
                done(i, analyse_bag(bag, out, settings,
                                    progress=lambda n, d=before: bar.update(d + n - bar.n),
                                    stop=interrupt.requested,
                                    stage=lambda name, b=bag.name: stage(b, name)))
        else:
            ctx = multiprocessing.get_context("spawn")
            manager = SyncManager(ctx=ctx)
            manager.start(_ignore_signals)  # its queue must outlive a Ctrl-C
            try:
                stop = (manager.Event(), manager.Value("i", 0))
                with ProcessPoolExecutor(jobs, mp_context=ctx,
                                         initializer=interrupt.install_in_worker,
                                         initargs=stop) as pool:
                    _run_pool(pool, manager.Queue(), stop, bags, out_dirs, settings,
                              outcomes, done, lambda got: _drain(got, bar, stage))
            finally:
                manager.shutdown()
    finally:
        bar.close()
    return [o for o in outcomes if o is not None]


def _run_pool(pool: ProcessPoolExecutor, q: Any, stop: tuple[Any, Any], bags: Sequence[Path],
              out_dirs: Sequence[Path], settings: AnalysisSettings,
              outcomes: list[BagOutcome | None], done: Callable[[int, BagOutcome], None],
              drain: Callable[[Any], None]) -> None:
    futures: dict[Future[BagOutcome], int] = {
        pool.submit(_worker, str(b), str(o), settings, q): i
        for i, (b, o) in enumerate(zip(bags, out_dirs, strict=True))}
    pending = set(futures)
    while pending:
        finished, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
        drain(q)
        if interrupt.requested() and not stop[0].is_set():
            stop[1].value = interrupt.requested()
            stop[0].set()  # each worker's watcher sends its process the signal
            for fut in pending:
                fut.cancel()
        for fut in finished:
            i = futures[fut]
            if fut.cancelled():
                outcomes[i] = _interrupted(bags[i], out_dirs[i])
                continue
            try:
                outcome = fut.result()
            except BagInputError as err:  # raised before the bag was opened
                outcome = BagOutcome(str(bags[i]), str(out_dirs[i]), EXIT_BAD_INPUT, str(err))
            done(i, outcome)
    drain(q)


def _drain(q: Any, bar: tqdm, stage: Callable[[str, str], None]) -> None:
    while True:
        try:
            item = q.get_nowait()
        except queue.Empty:
            return
        if isinstance(item, tuple):  # (bag, stage)
            stage(*item)
        else:
            bar.update(item)


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.2f}"
    return str(v)


def _row(o: BagOutcome) -> dict[str, Any]:
    h = o.headline
    row = {c: h.get(c) for c in COMBINED_COLUMNS}
    row["bag"] = h.get("bag") or Path(o.bag).name
    row["exit"] = o.exit_code
    if o.error and not h:
        row["verdict"] = o.error
    return row


def combined_table(outcomes: Sequence[BagOutcome]) -> str:
    """The combined summary as a fixed-width text table."""
    rows = [[_fmt(v) for v in _row(o).values()] for o in outcomes]
    heads = list(COMBINED_COLUMNS)
    widths = [max(len(h), *(len(r[j]) for r in rows)) if rows else len(h)
              for j, h in enumerate(heads)]
    widths[-1] = len(heads[-1])  # the verdict, last and unpadded: it may be long

    def line(cells: Sequence[str]) -> str:
        return "  ".join(c.ljust(w) if j < len(cells) - 1 else c
                         for j, (c, w) in enumerate(zip(cells, widths, strict=True))).rstrip()
    return "\n".join([line(heads), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def write_combined(path: Path, outcomes: Sequence[BagOutcome]) -> None:
    """sessions.csv: one row per bag, COMBINED_COLUMNS (written whole, then renamed)."""
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=list(COMBINED_COLUMNS))
    w.writeheader()
    for o in outcomes:
        w.writerow({k: ("" if v is None else v) for k, v in _row(o).items()})
    write_atomic(path, text.getvalue())
