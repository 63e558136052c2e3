"""How well the observed-mode estimator finds the true driveline mode (docs/observed_mode.md).

``python -m validation.observed_mode_accuracy [--source sessions|linear] [--out DIR]``
(``make accuracy``): simulated runs at held operating points, the truth the linear model's
driveline eigenvalue there; per window length (1, 2, 4, 8 s) and sensor noise (the bundled
sensors', and 3x), the frequency and damping-ratio bias, spread, median standard error and
90 % interval coverage over windows half a window apart, beside Au's uncertainty law (the
bound for a lightly damped mode under broadband excitation at high signal-to-noise ratio).
Prints the table and draws docs/figures/observed_mode_accuracy.png.

Sources: ``sessions`` rides each point as a manoeuvre on a rough road (the sessions package,
the nonlinear model, the bundled sensor model) and feeds the bag's messages through the
node's InputDispatcher; ``linear`` drives the linear model itself with coloured noise
(validation/linear_oracle.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.model import OperatingPoint, analyse, load_parameters
from chatter_monitor.observed_mode import DrivelineModeEstimator, ModeEstimatorSettings
from chatter_monitor.sessions.sensors import DEFAULT_SENSORS
from validation.linear_oracle import simulate_linear

if TYPE_CHECKING:
    from chatter_monitor.model import MotorcycleParameters

__all__ = ["CASES", "Case", "Summary", "au_bound", "main", "summarise", "window_estimates"]

WINDOWS_S = (1.0, 2.0, 4.0, 8.0)
NOISE_FACTORS = (1.0, 3.0)
Z90 = 1.6448536269514722  # the two-sided 90 % point of the standard normal
BUNDLED_MANOEUVRE = Path(__file__).resolve().parents[1] / "config" / "manoeuvres" / \
    "braking_turn.yaml"
"""the bundled session whose road the held points are ridden on"""
_WAYPOINT_KEYS = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz", "yaw_rate")
DEFAULT_FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / \
    "observed_mode_accuracy.png"


def _sensor_noise(channel: str) -> float:
    suite = DEFAULT_SENSORS
    spec = suite.wrench if channel == "fz" else suite.suspension
    return spec.quantities[channel].noise_sd


NOISE_SD = {c: _sensor_noise(c) for c in ("wheel_speed", "swingarm_angle", "fz")}
"""the bundled sensors' noise per channel (SI)"""


@dataclass(frozen=True)
class Case:
    """One held operating point and setup."""

    name: str
    op: OperatingPoint
    changes: dict[str, float]
    """parameter changes from the reference set"""


# the reference braking region's middle and start (config/reference_braking_region.yaml)
CASES = (
    Case("stable setup (c_s 1000), mid-region",
         OperatingPoint(speed=66.6667, roll=0.296706, swingarm_angle=0.217293, fx=-36.0,
                        fy=40.968, fz=-134.0), {"c_s": 1000.0}),
    Case("reference, region start",
         OperatingPoint(speed=72.2222, roll=0.139626, swingarm_angle=0.249582, fx=-36.0,
                        fy=19.114, fz=-136.0), {}),
)


@dataclass(frozen=True)
class Summary:
    """One (case, noise, window) cell of the table."""

    windows: int
    usable: int
    f_bias: float
    f_sd: float
    f_se: float
    f_cover: float
    z_bias: float
    z_sd: float
    z_se: float
    z_cover: float


def case_parameters(case: Case) -> MotorcycleParameters:
    """The reference parameters with the case's changes."""
    return dataclasses.replace(load_parameters(reference_parameters_path()), **case.changes)


def truth(case: Case) -> complex:
    """The linear model's driveline eigenvalue at the case's operating point (1/s)."""
    return complex(analyse(case.op, case_parameters(case)).modes.driveline.eigenvalue)


def window_estimates(stamps_ns: np.ndarray, channels: dict[str, np.ndarray], window_s: float,
                     skip_s: float = 1.0) -> np.ndarray:
    """Rows (f, f se, zeta, zeta se) of windows half a window apart, after ``skip_s``."""
    est = DrivelineModeEstimator(ModeEstimatorSettings(window_s=window_s))
    for c, v in channels.items():
        est.add_run(c, stamps_ns, v)
    step = round(window_s * 0.5e9)
    first = int(stamps_ns[0]) + round((skip_s + window_s) * 1e9)
    rows = []
    for end in range(first, int(stamps_ns[-1]) + 1, step):
        m = est.fit(end)
        rows.append((m.frequency_hz, m.frequency_hz_se, m.damping_ratio, m.damping_ratio_se))
    return np.array(rows, dtype=float).reshape(-1, 4)


def summarise(rows: np.ndarray, lam: complex) -> Summary:
    """Bias, spread, median se and 90 % coverage of the usable rows against ``lam``."""
    f_true = lam.imag / (2.0 * math.pi)
    z_true = -lam.real / abs(lam)
    ok = np.isfinite(rows).all(axis=1)
    r = rows[ok]
    if not r.size:
        nan = math.nan
        return Summary(len(rows), 0, nan, nan, nan, nan, nan, nan, nan, nan)
    df, dz = r[:, 0] - f_true, r[:, 2] - z_true
    return Summary(
        windows=len(rows), usable=int(ok.sum()),
        f_bias=float(df.mean()), f_sd=float(df.std(ddof=1)) if len(r) > 1 else math.nan,
        f_se=float(np.median(r[:, 1])),
        f_cover=float(np.mean(np.abs(df) <= Z90 * r[:, 1])),
        z_bias=float(dz.mean()), z_sd=float(dz.std(ddof=1)) if len(r) > 1 else math.nan,
        z_se=float(np.median(r[:, 3])),
        z_cover=float(np.mean(np.abs(dz) <= Z90 * r[:, 3])))


def au_bound(lam: complex, window_s: float) -> tuple[float, float]:
    """Au's uncertainty law: the smallest (f sd (Hz), zeta sd) a window of ``window_s`` allows.

    For one lightly damped mode under broadband excitation at high signal-to-noise ratio, the
    coefficients of variation of frequency and damping ratio are sqrt(zeta / (2 pi N_c)) and
    sqrt(1 / (2 pi zeta N_c)), N_c = f T the cycles in the window (Au, MSSP 2014,
    "Uncertainty law in ambient modal identification", part I; Au, *Operational Modal Analysis*,
    Springer 2017, ch. 15); a noisier window can only do worse.
    """
    f = lam.imag / (2.0 * math.pi)
    zeta = abs(lam.real) / abs(lam)
    cycles = f * window_s
    return f * math.sqrt(zeta / (2.0 * math.pi * cycles)), \
        zeta * math.sqrt(1.0 / (2.0 * math.pi * zeta * cycles))


def linear_runs(case: Case, noise: float, seeds: range, duration_s: float
                ) -> list[tuple[np.ndarray, dict[str, np.ndarray]]]:
    """The case on the linear model driven by coloured noise, one run per seed."""
    p = case_parameters(case)
    out = []
    for seed in seeds:
        run = simulate_linear(case.op, p, duration_s, seed, noise_factor=noise)
        out.append((run.stamps_ns, run.channels))
    return out


def held_manoeuvre(case: Case, seed: int, duration_s: float) -> dict[str, Any]:
    """A manoeuvre document holding the case's point on the bundled sessions' road."""
    bundled = yaml.safe_load(BUNDLED_MANOEUVRE.read_text(encoding="utf-8"))
    point = {k: v for k, v in vars(case.op).items() if v is not None and k in _WAYPOINT_KEYS}
    doc: dict[str, Any] = {
        "name": f"held_{seed}", "seed": 1000 + seed, "duration": duration_s,
        "setup": {"params": "reference", "changes": dict(case.changes)},
        "waypoints": [{"time": 0.0, **point}, {"time": duration_s, **point}],
    }
    road = bundled.get("road")
    if road is not None:
        road = dict(road)
        if "seed" in road:
            road["seed"] = int(road["seed"]) + 7919 * (seed + 1)  # a road of its own per run
        doc["road"] = road
    return doc


def session_runs(case: Case, noise: float, seeds: range, duration_s: float, cache: Path
                 ) -> list[tuple[np.ndarray, dict[str, np.ndarray]]]:
    """The case ridden as sessions (a bag each, kept in ``cache``), the channels as measured.

    The channels as the node's adapters read them from the bag; at ``noise`` above 1 the
    bundled sensors' noise is raised to that multiple by adding independent Gaussian noise
    of sd sqrt(noise^2 - 1) times theirs (the same ride, noisier sensors).
    """
    from chatter_monitor.sessions.manoeuvre import manoeuvre_from_mapping
    from chatter_monitor.sessions.session import make_session

    out = []
    for seed in seeds:
        doc = held_manoeuvre(case, seed, duration_s)
        key = hashlib.sha256(yaml.safe_dump(doc, sort_keys=True).encode()).hexdigest()[:12]
        bag = cache / f"{doc['name']}_{key}"
        if not (bag / "metadata.yaml").is_file():
            manoeuvre = manoeuvre_from_mapping(doc, f"{bag.name}.yaml",
                                               BUNDLED_MANOEUVRE.parent)
            make_session(manoeuvre, bag, force=True)
        stamps, channels = bag_channels(bag)
        if noise > 1.0:
            rng = np.random.default_rng([seed, round(100 * noise)])
            extra = math.sqrt(noise**2 - 1.0)
            channels = {c: v + extra * NOISE_SD[c] * rng.standard_normal(v.size)
                        for c, v in channels.items()}
        out.append((stamps, channels))
    return out


def bag_channels(bag: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Wheel speed, swingarm angle and Fz (SAE) of a session's bag, as the adapters read them.

    The suspension and the wrench sample at the same instants in the bundled sensor model.
    """
    from rosbags.highlevel import AnyReader

    from msg_adapters import adapter_for

    read = {"/rear_suspension/joint_states": [
                ("swingarm_angle", adapter_for("suspension", "sensor_msgs/msg/JointState"),
                 {"joint": "swingarm"}),
                ("wheel_speed", adapter_for("wheel_speed", "sensor_msgs/msg/JointState"),
                 {"joint": "rear_wheel"})],
            "/rear_tyre/wrench": [
                ("fz", adapter_for("tyre_force", "geometry_msgs/msg/WrenchStamped"), {})]}
    values: dict[str, list[tuple[int, float]]] = {c: [] for rs in read.values() for c, _, _ in rs}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in read]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            for channel, adapter, options in read[conn.topic]:
                stamp, value = adapter(msg, options)
                if channel == "fz":
                    value = value[2]
                values[channel].append((int(stamp), float(value)))
    stamps = np.array([t for t, _ in values["wheel_speed"]], dtype=np.int64)
    channels = {}
    for c, pairs in values.items():
        t = np.array([t for t, _ in pairs], dtype=np.int64)
        if not np.array_equal(t, stamps):
            raise ValueError(f"{bag}: {c} is not sampled with the wheel speed")
        channels[c] = np.array([v for _, v in pairs])
    return stamps, channels


def table(results: dict[tuple[str, float, float], Summary],
          bounds: dict[tuple[str, float], tuple[float, float]],
          truths: dict[str, complex]) -> str:
    """The results as a Markdown table."""
    lines = ["| case | noise | window (s) | delay (s) | windows | f bias (Hz) | f sd (Hz) | "
             "f se (Hz) | f 90 % cover | zeta bias | zeta sd | zeta se | zeta 90 % cover | "
             "Au f sd (Hz) | Au zeta sd |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    margin = ModeEstimatorSettings().arrival_margin_s
    half_update = 0.5 / ModeEstimatorSettings().update_hz
    for (name, noise, window), s in results.items():
        lam = truths[name]
        bf, bz = bounds[(name, window)]
        lines.append(
            f"| {name} (f {lam.imag / (2 * math.pi):.2f} Hz, zeta {-lam.real / abs(lam):.4f})"
            f" | {noise:g}x | {window:g} | {window / 2 + margin + half_update:.2f} | "
            f"{s.usable}/{s.windows} | {s.f_bias:+.3f} | {s.f_sd:.3f} | {s.f_se:.3f} | "
            f"{s.f_cover:.0%} | {s.z_bias:+.4f} | {s.z_sd:.4f} | {s.z_se:.4f} | "
            f"{s.z_cover:.0%} | {bf:.3f} | {bz:.4f} |")
    return "\n".join(lines)


def figure(results: dict[tuple[str, float, float], Summary],
           bounds: dict[tuple[str, float], tuple[float, float]], out: Path) -> Path:
    """Bias and spread of frequency and damping ratio, and coverage, against window length."""
    from matplotlib.figure import Figure  # no pyplot: no global state, no display needed

    fig = Figure(figsize=(14, 4.6))
    ax_f, ax_z, ax_c = fig.subplots(1, 3)
    names = sorted({k[0] for k in results}, key=[c.name for c in CASES].index)
    colours = dict(zip(names, ("tab:blue", "tab:red", "tab:green"), strict=False))
    pairs = list(dict.fromkeys((name, noise) for name, noise, _ in results))
    for name, noise in pairs:
        windows = [w for (n, q, w) in results if n == name and q == noise]
        cells = [results[(name, noise, w)] for w in windows]
        style = "-" if noise == 1.0 else "--"
        label = f"{name}, {noise:g}x noise"
        shift = 0.97 if noise == 1.0 else 1.03
        x = np.array(windows) * shift
        ax_f.errorbar(x, [c.f_bias for c in cells], yerr=[c.f_sd for c in cells],
                      fmt="o" + style, color=colours[name], capsize=3, label=label)
        ax_z.plot(windows, [c.z_sd for c in cells], "o" + style, color=colours[name],
                  label=f"{label}: sd")
        ax_z.plot(windows, [c.z_se for c in cells], "x:", color=colours[name])
        ax_c.plot(windows, [100 * c.z_cover for c in cells], "o" + style, color=colours[name],
                  label=f"{label}: zeta")
        ax_c.plot(windows, [100 * c.f_cover for c in cells], "s:", color=colours[name],
                  ms=4)
        if noise == NOISE_FACTORS[0]:
            ax_z.plot(windows, [bounds[(name, w)][1] for w in windows], "-", lw=3,
                      alpha=0.3, color=colours[name], label=f"{name}: Au's law")
    ax_f.axhline(0.0, color="k", lw=0.8)
    for y in (-0.1, 0.1):
        ax_f.axhline(y, color="grey", lw=0.8, ls=":")
    ax_f.set(xscale="log", xlabel="window (s)", ylabel="frequency error (Hz)",
             title="(a) frequency: bias +- sd")
    ax_f.legend(fontsize=7)
    ax_z.axhline(0.003, color="grey", lw=0.8, ls=":")
    ax_z.set(xscale="log", yscale="log", xlabel="window (s)", ylabel="damping ratio",
             title="(b) damping ratio: sd (o), median se (x)")
    ax_z.legend(fontsize=7)
    ax_c.axhspan(85, 95, color="grey", alpha=0.15)
    ax_c.set(xscale="log", xlabel="window (s)", ylabel="90 % interval coverage (%)",
             title="(c) coverage: zeta (o), frequency (s)", ylim=(40, 102))
    ax_c.legend(fontsize=7)
    for ax in (ax_f, ax_z, ax_c):
        ax.set_xticks(WINDOWS_S, [f"{w:g}" for w in WINDOWS_S])
        ax.set_xticks([], minor=True)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the study, print the table, draw the figure."""
    parser = argparse.ArgumentParser(prog="python -m validation.observed_mode_accuracy",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--source", choices=("sessions", "linear"), default="sessions")
    parser.add_argument("--seeds", type=int, default=3, help="runs per case and noise level")
    parser.add_argument("--duration", type=float, default=24.0, help="seconds per run")
    parser.add_argument("--figure", type=Path, default=DEFAULT_FIGURE)
    parser.add_argument("--cache", type=Path, default=Path("out/observed_mode_accuracy"),
                        help="where the sessions source keeps its bags")
    args = parser.parse_args(argv)
    results: dict[tuple[str, float, float], Summary] = {}
    bounds: dict[tuple[str, float], tuple[float, float]] = {}
    truths: dict[str, complex] = {}
    for case in CASES:
        lam = truths[case.name] = truth(case)
        for window in WINDOWS_S:
            bounds[(case.name, window)] = au_bound(lam, window)
        for noise in NOISE_FACTORS:
            if args.source == "linear":
                runs = linear_runs(case, noise, range(args.seeds), args.duration)
            else:
                runs = session_runs(case, noise, range(args.seeds), args.duration, args.cache)
            for window in WINDOWS_S:
                rows = np.vstack([window_estimates(t, ch, window) for t, ch in runs])
                results[(case.name, noise, window)] = summarise(rows, lam)
            print(f"{case.name}, {noise:g}x noise: done", file=sys.stderr, flush=True)
    print(f"source: {args.source}, {args.seeds} runs of {args.duration:g} s per case and "
          "noise level")
    print(table(results, bounds, truths))
    print(f"figure: {figure(results, bounds, args.figure)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
