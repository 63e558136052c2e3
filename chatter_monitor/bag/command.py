"""``chatter_analyze BAG [BAG ...]``: the bag half of the command (docs/offline_analysis.md).

Argument parsing is :mod:`chatter_monitor.cli.analyze`'s.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from chatter_monitor.bag import interrupt
from chatter_monitor.bag.errors import EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_OK, BagInputError
from chatter_monitor.bag.outputs import check_outputs
from chatter_monitor.bag.parallel import analyse_bags, combined_table, write_combined
from chatter_monitor.bag.pipeline import AnalysisSettings
from chatter_monitor.bag.reader import find_bags

if TYPE_CHECKING:
    import argparse

    from chatter_monitor.bag.end_to_end import BagOutcome

__all__ = ["exit_status", "headline_text", "out_dirs", "run_bags"]

_PROG = "chatter_analyze"


def out_dirs(bags: list[Path], out: str | None) -> tuple[Path, list[Path]]:
    """The top folder and each bag's report folder."""
    if len(bags) == 1:
        top = Path(out) if out else Path("out") / bags[0].stem
        return top, [top]
    top = Path(out) if out else Path("out")
    names = [b.stem for b in bags]
    dirs = []
    for b, name in zip(bags, names, strict=True):
        # two bags of the same name (in different folders): prefix the parent's
        unique = name if names.count(name) == 1 else f"{b.parent.name}_{name}"
        dirs.append(top / unique)
    return top, dirs


def _s(x: float | None) -> str:
    return "none" if x is None else f"{x:.2f} s"


def headline_text(o: BagOutcome) -> str:
    """The few lines printed for one bag."""
    if not o.headline:
        return f"{_PROG}: {o.bag}: error: {o.error}"
    h = o.headline
    speed = (h["duration_s"] / h["wall_time_s"]) if h["wall_time_s"] else float("inf")
    lead = h["lead_time_s"]
    lead_text = "n/a" if lead is None else (f"{lead:+.2f} s ("
                                            + ("ahead" if lead >= 0 else "late") + ")")
    others = [n for n in h.get("outputs", []) if n != "summary.json"]
    until = h.get("analysed_until_s")
    read_to = "" if until is None or until >= h["duration_s"] - 0.1 else (
        f" (analysed to {until:.2f} s)")
    lines = [
        f"{_PROG}: {o.bag}",
        f"  report          {o.out_dir}/summary.json"
        + (f" ({', '.join(others)})" if others else ""),
        f"  session         {h['duration_s']:.1f} s{read_to}, {h['cycles']} cycles, analysed "
        f"in {h['wall_time_s']:.1f} s ({speed:.1f}x real time)",
        f"  predicted onset {_s(h['predicted_onset_s'])}   observed onset "
        f"{_s(h['observed_onset_s'])}   lead time {lead_text}",
        f"  verdict         {h['verdict']}",
    ]
    gap = h.get("observed_onset_after_gap_s")
    if gap:
        lines.append(f"  note            the observed onset follows a gap in the data "
                     f"({gap[0]:.2f}-{gap[1]:.2f} s): the chatter may have begun in it")
    if h["min_speed_margin"] is not None:
        lines.append(f"  min margin      {h['min_speed_margin']:+.2f} m/s at "
                     f"{h['min_speed_margin_time_s']:.2f} s")
    if o.interrupted:
        lines.append(f"  INTERRUPTED     partial report up to {h.get('analysed_until_s')} s "
                     "(complete: false, interrupted: true)")
    elif o.exit_code == EXIT_INCOMPLETE:
        n = h.get("problem_count", 0)
        lines.append(f"  INCOMPLETE      complete: false ({n} problem{'s' * (n != 1)}, "
                     f"{h.get('skipped_messages', 0)} messages lost or undecodable): see "
                     "summary.json 'problems' and 'skipped'")
    return "\n".join(lines)


def exit_status(outcomes: list[BagOutcome]) -> int:
    """The command's exit status over the bags (docs/offline_analysis.md, "Exit status")."""
    stopped = [o.exit_code for o in outcomes if o.interrupted]
    if stopped:
        return stopped[0]
    codes = {o.exit_code for o in outcomes}
    if EXIT_BAD_INPUT in codes:
        return EXIT_BAD_INPUT
    if EXIT_INCOMPLETE in codes:
        return EXIT_INCOMPLETE
    return EXIT_OK


def run_bags(args: argparse.Namespace) -> int:
    """Analyse the bags named in ``args``; returns the exit status."""
    if args.jobs is not None and args.jobs < 1:
        print(f"{_PROG}: error: --jobs must be at least 1", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        bags = find_bags(args.bags)
        settings = AnalysisSettings.load(args.config, args.params)
        top, dirs = out_dirs(bags, args.out)
        check_outputs(bags, dirs, [top / "sessions.csv"] if len(bags) > 1 else [])
    except BagInputError as err:
        print(f"{_PROG}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT

    def done(o: BagOutcome) -> None:
        if o.headline and not args.json:
            print(headline_text(o), flush=True)
        if o.error:
            print(f"{_PROG}: {o.bag}: {'error' if not o.headline else 'warning'}: {o.error}",
                  file=sys.stderr, flush=True)

    try:
        with interrupt.handle_signals(_PROG):
            outcomes = analyse_bags(bags, dirs, settings, jobs=args.jobs, on_done=done)
    except KeyboardInterrupt:  # a second signal: abandoned, only temporary files were left
        print(f"{_PROG}: abandoned: no report written for the bags being analysed",
              file=sys.stderr)
        return interrupt.exit_status(interrupt.requested() or 2)
    if len(bags) > 1:
        top.mkdir(parents=True, exist_ok=True)
        write_combined(top / "sessions.csv", outcomes)
        if not args.json:
            print()
            print(combined_table(outcomes))
            print(f"\n{_PROG}: combined table written to {top / 'sessions.csv'}")
    if args.json:
        print(json.dumps([{"bag": o.bag, "out_dir": o.out_dir, "exit": o.exit_code,
                           "error": o.error, **o.headline} for o in outcomes], indent=2))
    return exit_status(outcomes)
