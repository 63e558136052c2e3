"""``make bench``: the performance figures, each measured beside its floor in one process.

Each figure is measured next to the floor that bounds it, in the same run (the machine is
shared and noisy: medians, and ratios to floors timed alongside, not single timings). The
command prints a table and ends with one JSON line holding every figure.

The bench is made of parts, one module each (``bench.<part>``), listed in
:data:`PARTS`. A part module has

- ``TITLE``: one line saying what it measures;
- ``KEYS``: the headline figures it fills (always present in the JSON line, null when the
  part cannot run);
- ``ROWS``: the table rows, :class:`~bench.common.Row`;
- ``run(settings) -> dict``: the figures (the ``KEYS`` and any others, JSON values), or
  :class:`~bench.common.PartUnavailable` with the reason it cannot run yet.

Run ``python -m bench --help`` for the options (``--quick`` for a smoke
run, ``--parts`` to run some of them).
"""

from bench.common import PartUnavailable, Row, Settings

__all__ = ["PARTS", "PartUnavailable", "Row", "Settings"]

PARTS = ("online", "batched", "bag_analysis", "node")
"""The parts, in the order they run."""
