"""What the session tests share: paths, a short manoeuvre, writing and simulating it."""

from __future__ import annotations

from pathlib import Path

import yaml

from chatter_monitor.cli.simulate import main

REPO = Path(__file__).resolve().parents[2]
MANOEUVRES = REPO / "config" / "manoeuvres"
BAGS = REPO / "bags"

# 1.6 s: from the braking region's start to 20 % of it, the rear unloading and roll
# building; with c_s lowered the driveline is unstable, as in braking_turn_chatter. Short so
# that a bag is written in about 2 s.
SHORT = {
    "name": "short_turn",
    "description": "a short piece of the braking region, for the tests",
    "seed": 7,
    "duration": 1.6,
    "setup": {"params": "reference", "changes": {"c_s": 350.0}},
    "waypoints": [
        {"time": 0.0, "speed": 72.2222, "roll": 0.139626, "swingarm_angle": 0.249582,
         "fx": -42.0, "fy": 21.784, "fz": -155.0},
        {"time": 0.8, "speed": 71.1111, "roll": 0.171042, "swingarm_angle": 0.243124,
         "fx": -42.0, "fy": 26.048, "fz": -150.8},
        {"time": 1.6, "speed": 70.0, "roll": 0.202458, "swingarm_angle": 0.236667,
         "fx": -42.0, "fy": 30.093, "fz": -146.6},
    ],
}


def write_manoeuvre(folder: Path, data: dict, name: str = "short_turn.yaml") -> Path:
    """Write a manoeuvre mapping as YAML into ``folder``; its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def simulate_to(manoeuvre: Path, out: Path, *extra: str) -> None:
    """Run chatter_simulate (in process) and insist that it succeeds."""
    status = main([str(manoeuvre), "--out", str(out), "--quiet", *extra])
    assert status == 0
