"""``make demo``'s session part: a bag's report headline, then the bag through the live node.

    python -m chatter_monitor.bag.demo REPORT_DIR [--duration S] [--rate R]

docs/sessions.md, "make demo". The ROS environment (ROS_DOMAIN_ID, ...) is the caller's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from chatter_monitor.bag.end_to_end import BagOutcome, headline, headline_text
from chatter_monitor.bag.live import run_live
from chatter_monitor.health import Level

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Print the headline, run the live node on the bag, print its level changes."""
    parser = argparse.ArgumentParser(prog="python -m chatter_monitor.bag.demo",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("report", type=Path, help="folder chatter_analyze wrote")
    parser.add_argument("--duration", type=float, default=5.0,
                        help="bag seconds to replay (default 5)")
    parser.add_argument("--rate", type=float, default=0.5,
                        help="replay rate (default 0.5: room for the node on 2 cores)")
    args = parser.parse_args(argv)
    try:
        summary = json.loads((args.report / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        print(f"demo: cannot read {args.report / 'summary.json'}: {err}", file=sys.stderr)
        return 2
    bag = summary["bag"]["path"]
    print(headline_text(BagOutcome(bag, str(args.report), 0, headline=headline(summary))))
    t0 = int(summary["bag"]["start_time_ns"])
    params = summary["outputs"].get("motorcycle_parameters")
    print(f"\nreplaying {args.duration:g} s of the bag at x{args.rate:g} into "
          "chatter_monitor_node (use_sim_time) ...", flush=True)
    run = run_live(bag, params_file=None if params is None else args.report / params,
                   rate=args.rate, duration_s=args.duration)
    for d in run.level_changes():
        print(f"  node  {(d.t_ns - t0) * 1e-9:6.2f} s  {Level(d.level).name:<5} {d.message}")
    print("offline analysis, same span:")
    for c in summary["level_changes"]:
        if c["time_s"] <= args.duration:
            print(f"  bag   {c['time_s']:6.2f} s  {c['to']:<5} {c['message']}")
    if run.node_exit not in (0, None) or run.replay_exit not in (0, None):
        print(f"demo: node exit {run.node_exit}, replay exit {run.replay_exit}\n"
              f"{run.node_log[-2000:]}\n{run.replay_output[-2000:]}", file=sys.stderr)
        return 1
    print("node stopped.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
