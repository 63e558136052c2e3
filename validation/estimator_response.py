"""The operating-point estimator's low-pass: magnitude and group delay (docs/operating_point.md).

``make figures`` draws docs/figures/estimator_response.png: the analog design and the filter
as it runs at the sensors' rates (its frequency response from its own coefficients for that
step), the 17-22 Hz chatter band shaded, with the former cascade of four first-order
sections at 2 Hz for comparison.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot: no global state, no display needed

from chatter_monitor.estimator import EstimatorSettings

RATES_HZ = (100.0, 500.0)
"""the slowest input (the speed) and the suspension's and the tyre force's"""
BAND_HZ = (17.0, 22.0)


def discrete_response(settings: EstimatorSettings, fs: float, f: np.ndarray) -> np.ndarray:
    """The running filter's frequency response at step 1/fs: its sections' b / a in cascade."""
    z = np.exp(2j * np.pi * f / fs)
    h = np.ones_like(z)
    for sec in settings.design.sections:
        b0, b1, b2, a1, a2 = sec.discrete(1.0 / fs)[:5]
        h *= (b0 + b1 / z + b2 / z**2) / (1.0 + a1 / z + a2 / z**2)
    return h


def analog_response(settings: EstimatorSettings, f: np.ndarray) -> np.ndarray:
    """The continuous design's H(i 2 pi f)."""
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for sec in settings.design.sections:
        h *= (1.0 / (sec.tau * s + 1.0) if sec.first_order
              else sec.d + (sec.c1 * s + sec.c0) / (s * s + sec.a1 * s + sec.a0))
    return h


def group_delay(h: np.ndarray, f: np.ndarray) -> np.ndarray:
    """-d phase / d omega (s) by differences of the unwrapped phase."""
    return -np.gradient(np.unwrap(np.angle(h)), 2 * np.pi * f)


def make(out_dir: Path) -> Path:
    """Draw the figure into ``out_dir/estimator_response.png``."""
    settings = EstimatorSettings()
    f = np.linspace(0.02, 49.0, 4000)
    old = (1.0 / (1.0 + 2j * np.pi * f / (2 * np.pi * 2.0) * 1.0)) ** 4  # 4 x 2 Hz, analog
    curves = [("analog design", analog_response(settings, f), "k", "-")]
    curves += [(f"at {fs:g} Hz samples", discrete_response(settings, fs, f), colour, "--")
               for fs, colour in zip(RATES_HZ, ("tab:red", "tab:blue"), strict=True)]
    fig = Figure(figsize=(11, 4.5))
    ax_mag, ax_delay = fig.subplots(1, 2)
    for ax in (ax_mag, ax_delay):
        ax.axvspan(*BAND_HZ, color="0.85", label="chatter band 17-22 Hz")
    for label, h, colour, style in curves:
        ax_mag.plot(f, 20 * np.log10(np.abs(h)), style, color=colour, label=label)
        ax_delay.plot(f, 1e3 * group_delay(h, f), style, color=colour, label=label)
    ax_mag.plot(f, 20 * np.log10(np.abs(old)), ":", color="0.4",
                label="4 first-order sections at 2 Hz")
    ax_delay.plot(f, 1e3 * group_delay(old, f), ":", color="0.4",
                  label="4 first-order sections at 2 Hz")
    ax_mag.axhline(-40.0, color="tab:green", lw=0.8, label="-40 dB")
    ax_mag.set(xlabel="frequency (Hz)", ylabel="magnitude (dB)", ylim=(-100, 5),
               title=f"inverse Chebyshev, order {settings.order}, "
                     f"{settings.stopband_db:g} dB from {settings.cutoff_hz:g} Hz")
    ax_delay.axhline(1e3 * settings.delay_s, color="k", lw=0.6)
    ax_delay.set(xlabel="frequency (Hz)", ylabel="group delay (ms)", ylim=(0, 350),
                 xlim=(0, 16), title=f"delay at low frequency {1e3 * settings.delay_s:.0f} ms")
    ax_mag.legend(fontsize=7, loc="lower left")
    ax_delay.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    path = out_dir / "estimator_response.png"
    fig.savefig(path, dpi=110)
    return path


def main() -> None:
    """Print the rejection over the chatter band and the delay (docs/operating_point.md)."""
    settings = EstimatorSettings()
    band = np.linspace(*BAND_HZ, 201)
    print(f"delay at low frequency {settings.delay_s * 1e3:.1f} ms, settling "
          f"{settings.settle_s:.2f} s")
    for fs in (100.0, 200.0, 500.0, 1000.0):
        worst = np.max(np.abs(discrete_response(settings, fs, band)))
        print(f"  at {fs:6g} Hz samples: at least {-20 * math.log10(worst):.1f} dB over "
              f"17-22 Hz")


if __name__ == "__main__":
    main()
