"""``chatter_simulate``: the console entry point (see :mod:`chatter_monitor.sessions.cli`).

    chatter_simulate MANOEUVRE.yaml --out BAG_DIR [--seed N] [--params P.yaml]
                     [--change NAME=VALUE ...] [--force] [--quiet]

Exit status: 0 bag written, 1 simulation or writing failed, 2 bad input.
"""

from __future__ import annotations

from chatter_monitor.sessions import cli

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run ``chatter_simulate`` with ``argv`` (default: the command line); the exit status."""
    return cli.main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
