"""The driveline's ringing in each bundled bag against the sensors' noise (bags/README.md).

``python -m validation.bag_ringing [BAG ...]`` (default: the three in bags/). For the measured
wheel speed, swingarm angle and tyre load: the 17-22 Hz RMS (4th-order Butterworth band-pass,
zero phase) in 0.5 s windows, its least, median and largest, set against the sensor noise's
RMS in the same band: white noise of standard deviation sd and a quantisation step q sampled
at fs puts sqrt((sd^2 + q^2 / 12) * 2 B / fs) into a band of width B.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from scipy.signal import butter, sosfiltfilt

BAGS = Path(__file__).resolve().parents[1] / "bags"
BAND_HZ = (17.0, 22.0)
WINDOW_S = 0.5
EARLY_S = 2.0
"""the windows before it: braking_turn_chatter's, before its chatter builds"""
#: (label, topic, sensor, quantity in the setup's noise record, unit, reads a message)
SIGNALS = (
    ("wheel speed", "/rear_suspension/joint_states", "suspension", "wheel_speed", "rad/s",
     lambda m: m.velocity[list(m.name).index("rear_wheel")]),
    ("swingarm angle", "/rear_suspension/joint_states", "suspension", "swingarm_angle", "rad",
     lambda m: m.position[list(m.name).index("swingarm")]),
    ("Fz", "/rear_tyre/wrench", "wrench", "fz", "N", lambda m: m.wrench.force.z),
)


def read_signals(bag: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict]:
    """Each signal's (stamps in s from the start, values), and the setup record."""
    raw: dict[str, list[tuple[int, object]]] = {}
    topics = {s[1] for s in SIGNALS} | {"/session/setup"}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in topics]
        for conn, _, data in reader.messages(connections=conns):
            raw.setdefault(conn.topic, []).append(reader.deserialize(data, conn.msgtype))
    setup = yaml.safe_load(raw.pop("/session/setup")[0].data)  # type: ignore[attr-defined]
    start = setup["start_time_ns"]
    out = {}
    for label, topic, *_, value in SIGNALS:
        msgs = raw[topic]
        t = np.array([(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec - start) * 1e-9
                      for m in msgs])
        out[label] = (t, np.array([float(value(m)) for m in msgs]))
    return out, setup


def band_rms(t: np.ndarray, y: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """RMS of y band-passed to 17-22 Hz in consecutive 0.5 s windows: (window starts, rms).

    The first and last 0.5 s (the zero-phase filter's ends) are left out.
    """
    sos = butter(4, BAND_HZ, btype="band", fs=fs, output="sos")
    filtered = sosfiltfilt(sos, y - np.mean(y))
    starts = np.arange(WINDOW_S, t[-1] - 2 * WINDOW_S + 1e-9, WINDOW_S)
    rms = np.array([np.sqrt(np.mean(filtered[(t >= a) & (t < a + WINDOW_S)] ** 2))
                    for a in starts])
    return starts, rms


def noise_in_band(sd: float, resolution: float, fs: float) -> float:
    """The RMS white noise and quantisation put into the 17-22 Hz band."""
    return math.sqrt((sd**2 + resolution**2 / 12.0) * 2.0 * (BAND_HZ[1] - BAND_HZ[0]) / fs)


def ringing(bag: Path) -> list[dict]:
    """Per signal: the band RMS's least, median and largest window, and the noise's."""
    series, setup = read_signals(bag)
    rows = []
    for label, _, sensor, quantity, unit, _ in SIGNALS:
        spec = setup["topics"][sensor]
        fs = float(spec["rate_hz"])
        noise = spec["noise"][quantity]
        starts, rms = band_rms(*series[label], fs)
        rows.append({"signal": label, "unit": unit, "starts": starts, "rms": rms,
                     "least": float(rms.min()), "median": float(np.median(rms)),
                     "largest": float(rms.max()),
                     "early": float(rms[starts < EARLY_S].max()),
                     "noise": noise_in_band(noise["noise_sd"], noise["resolution"], fs)})
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the table bags/README.md quotes."""
    args = sys.argv[1:] if argv is None else argv
    bags = [Path(a) for a in args] or [BAGS / n for n in ("braking_turn_chatter",
                                                         "braking_turn_stable",
                                                         "straight_braking")]
    print("| bag | signal | 17-22 Hz RMS, 0.5 s windows: least / median / largest | "
          "largest before 2 s | sensor noise in the band | median / noise |")
    print("| --- | --- | --- | --- | --- | --- |")
    for bag in bags:
        for r in ringing(bag):
            print(f"| `{bag.name}` | {r['signal']} ({r['unit']}) | {r['least']:.3g} / "
                  f"{r['median']:.3g} / {r['largest']:.3g} | {r['early']:.3g} | "
                  f"{r['noise']:.2g} | "
                  f"{r['median'] / r['noise']:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
