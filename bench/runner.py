"""Run the bench parts, print the table, end with one JSON line holding every figure."""

from __future__ import annotations

import argparse
import importlib
import json
import math
import platform
import sys
import time
from collections.abc import Sequence
from types import ModuleType
from typing import Any, TextIO

from bench import PARTS
from bench.common import PartUnavailable, Row, Settings

__all__ = ["collect", "main", "render_table"]


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"bench.{name}")


def collect(parts: Sequence[str], settings: Settings, log: TextIO | None = None,
            ) -> tuple[dict[str, Any], dict[str, str], list[tuple[ModuleType, dict[str, Any]]]]:
    """Run ``parts``; (figures, reasons a part gave no figures, per part its module and figures).

    Every part's ``KEYS`` are in the figures, None when the part is unavailable or failed.
    """
    figures: dict[str, Any] = {}
    missing: dict[str, str] = {}
    ran: list[tuple[ModuleType, dict[str, Any]]] = []
    for name in parts:
        module = _load(name)
        t0 = time.perf_counter()
        if log is not None:
            print(f"[bench] {name}: {module.TITLE} ...", file=log, flush=True)
        try:
            got = dict(module.run(settings))
        except PartUnavailable as why:
            missing[name] = str(why)
            got = {}
        except Exception as err:  # one part's crash must not hide the others' figures
            missing[name] = f"failed: {type(err).__name__}: {err}"
            got = {}
        for key in module.KEYS:
            got.setdefault(key, None)
        got[f"{name}_seconds"] = round(time.perf_counter() - t0, 2)
        figures.update(got)
        ran.append((module, got))
    return figures, missing, ran


def _fmt(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value != 0.0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.2e}"
        return f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}"
    return str(value)


def render_table(ran: list[tuple[ModuleType, dict[str, Any]]], missing: dict[str, str]) -> str:
    """The human-readable table: per part its rows, value, unit, goal and verdict."""
    lines = []
    width = 60
    for module, got in ran:
        name = module.__name__.rsplit(".", 1)[-1]
        lines.append(f"== {name}: {module.TITLE}")
        if name in missing:
            lines.append(f"   not measured: {missing[name]}")
        rows: Sequence[Row] = module.ROWS
        for row in rows:
            value = got.get(row.key)
            if value is None and name in missing:
                continue
            met = row.met(value)
            verdict = "" if met is None else ("ok" if met else "MISSED")
            goal = f"goal {row.goal}" if row.goal else ""
            lines.append(f"   {row.label:<{width}} {_fmt(value):>10} {row.unit:<4} "
                         f"{goal:<12} {verdict}".rstrip())
    return "\n".join(lines)


def _goals(ran: list[tuple[ModuleType, dict[str, Any]]]) -> dict[str, bool]:
    return {row.key: met for module, got in ran for row in module.ROWS
            if (met := row.met(got.get(row.key))) is not None}


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m bench``: run, print the table, end with the JSON line."""
    ap = argparse.ArgumentParser(prog="python -m bench",
                                 description="The performance figures, side by side "
                                             "with their floors, in one process.")
    ap.add_argument("--quick", action="store_true",
                    help="a smoke run: a few repetitions (figures not meaningful)")
    ap.add_argument("--parts", default=",".join(PARTS),
                    help=f"comma-separated parts to run (default: {','.join(PARTS)})")
    ap.add_argument("--node-seconds", type=float, default=60.0,
                    help="seconds of load on the live node (default 60; make soak: 600)")
    args = ap.parse_args(argv)
    parts = [x.strip() for x in args.parts.split(",") if x.strip()]
    unknown = [x for x in parts if x not in PARTS]
    if unknown:
        ap.error(f"unknown part(s): {', '.join(unknown)} (known: {', '.join(PARTS)})")
    settings = Settings(quick=args.quick, node_seconds=args.node_seconds)
    t0 = time.perf_counter()
    figures, missing, ran = collect(parts, settings, log=sys.stderr)
    print(render_table(ran, missing))
    if "online_share_at_100hz_percent" in figures:
        print(f"\nAt rate_hz {settings.rate_hz:g} the analysis uses "
              f"{figures['online_share_at_100hz_percent']:.2f} % of the cycle period "
              f"(goal < 5 %).")
    record: dict[str, Any] = {
        **figures,
        "goals_met": _goals(ran),
        "unavailable": missing,
        "quick": settings.quick,
        "python": platform.python_version(),
        "bench_seconds": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(record, sort_keys=False, allow_nan=False, default=_json_default))
    crashed = [k for k, v in missing.items() if v.startswith("failed:")]
    return 1 if crashed else 0


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"not JSON: {value!r}")
