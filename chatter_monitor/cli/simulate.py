"""``chatter_simulate``: simulate a manoeuvre and write it as a rosbag2 MCAP bag.

Options and exit status: docs/sessions.md.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from chatter_monitor.cli.changes import add_change_option, parse_changes
from chatter_monitor.model import ModelError
from chatter_monitor.sessions.errors import (
    ManoeuvreError,
    OutputExistsError,
    SessionError,
)
from chatter_monitor.sessions.manoeuvre import describe_changes, load_manoeuvre
from chatter_monitor.sessions.session import make_session

if TYPE_CHECKING:
    from chatter_monitor.sessions.session import SessionResult

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "main"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2

_PROG = "chatter_simulate"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=_PROG,
        description="Simulate a manoeuvre with the nonlinear 3-DOF rear driveline model and "
                    "write the session as a rosbag2 bag with MCAP storage: the sensor topics "
                    "(noise, quantisation, latency), the ground truth and the setup.",
        epilog="Exit status: 0 bag written; 1 simulation or writing failed; 2 bad input.",
    )
    parser.add_argument("manoeuvre", metavar="MANOEUVRE.yaml",
                        help="manoeuvre file: waypoints of the operating point in time, the "
                             "setup, the seed and the sensors (config/manoeuvres/)")
    parser.add_argument("--out", required=True, metavar="BAG_DIR",
                        help="bag folder to create (its name is the session's)")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of the sensor noise (default: the manoeuvre file's)")
    parser.add_argument("--params", metavar="P.yaml", default=None,
                        help="motorcycle parameter file replacing the setup's (the setup's "
                             "changes still apply)")
    add_change_option(parser, "the setup's")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing bag folder at BAG_DIR")
    parser.add_argument("--quiet", action="store_true", help="no progress indication")
    return parser


class _Progress:
    """A progress line on stderr: rewritten in place on a terminal, a few lines otherwise."""

    def __init__(self, stream: TextIO, label: str) -> None:
        self.stream, self.label = stream, label
        self.tty = stream.isatty()
        self.start = time.monotonic()
        self.next_quarter = 0.25

    def __call__(self, stage: str, done: float, total: float) -> None:
        if stage == "simulate":
            fraction = done / total if total > 0 else 1.0
            line = (f"{self.label}: simulating {done:5.1f} / {total:.1f} s "
                    f"({fraction:4.0%}, {time.monotonic() - self.start:4.0f} s)")
            if self.tty:
                self.stream.write("\r" + line)
            elif fraction >= self.next_quarter - 1e-9:
                self.stream.write(line + "\n")
                while self.next_quarter <= fraction + 1e-9:
                    self.next_quarter += 0.25
        elif stage == "write" and done == 0.0:
            self.stream.write(("\n" if self.tty else "") + f"{self.label}: writing the bag\n")
        self.stream.flush()


def _summary(res: SessionResult) -> str:
    bag, pred = res.bag, res.prediction
    lines = [
        f"{_PROG}: wrote {bag.path} ({bag.size_bytes / 1e6:.2f} MB, "
        f"{(bag.end_ns - bag.start_ns) / 1e9:.2f} s, {sum(bag.message_counts.values())} "
        f"messages; simulation {res.simulation_wall_s:.1f} s)",
        f"  setup      {res.setup.params}, changes: {describe_changes(res.setup.changes)}; "
        f"seed {res.seed}",
    ]
    road = res.road
    if road is not None:
        named = f"ISO 8608 class {road.road_class}, " if road.road_class else ""
        ripple = road.torque_ripple
        lines.append(
            f"  road       {named}Gd(n0) {road.gd_n0:.3g} m^3, {road.n_min:g}-{road.n_max:g} "
            f"cycles/m, {road.profile().rms * 1e3:.3g} mm RMS; seed {road.seed}"
            + ("" if ripple is None else f"; torque ripple {ripple.amplitude:g} N m"))
    if pred.onset is None:
        lines.append(f"  predicted  driveline stable throughout (largest real part "
                     f"{pred.max_real_part:+.2f} 1/s at {pred.time_of_max:.2f} s)")
    else:
        o = pred.onset
        lines.append(f"  predicted  driveline unstable from {o.time:.2f} s "
                     f"({o.speed * 3.6:.1f} km/h, roll {math.degrees(o.roll):.1f} deg); "
                     f"largest real part {pred.max_real_part:+.2f} 1/s at "
                     f"{pred.time_of_max:.2f} s")
    lines += [f"  {topic:<32} {count:6d}" for topic, count in bag.message_counts.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run ``chatter_simulate``; return the exit status."""
    args = _parser().parse_args(argv)
    out = Path(args.out)
    try:
        changes = parse_changes(args.change)
        if args.seed is not None and args.seed < 0:
            raise ManoeuvreError(f"--seed {args.seed}: must be a non-negative integer")
        manoeuvre = load_manoeuvre(args.manoeuvre)
        progress = None if args.quiet else _Progress(sys.stderr, out.name)
        result = make_session(manoeuvre, out, seed=args.seed, params=args.params,
                              changes=changes, force=args.force, progress=progress)
    except (ManoeuvreError, OutputExistsError, ModelError) as err:
        print(f"{_PROG}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SessionError as err:  # SimulationError, BagWriteError
        print(f"{_PROG}: failed: {err}", file=sys.stderr)
        return EXIT_FAILED
    print(_summary(result))
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
