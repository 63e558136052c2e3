"""What the observed-chatter labels say: a sustained oscillation is chatter, a ringing is not.

Signals built with a known envelope: a limit cycle that overshoots and then holds a lower
level (the wheel speed of a bag from another simulator, 57 dB over quiet for 7.4 s, was
once called "transient (died out)"), one that lasts to the end of the signal, one whose
level beats, and stable modes ringing down after a kick.
"""

import math

import numpy as np
import pytest

from chatter_monitor.bag.chatter import DetectorSettings, observe_chatter

FS = 500.0
F = 19.5


def quiet(duration, sd, seed):
    t = np.arange(int(duration * FS)) / FS
    return t, sd * np.random.default_rng(seed).standard_normal(t.size)


def limit_cycle(t, start, end, peak, level, rise=0.15, settle=0.6):
    """An envelope up to ``peak`` in ``rise`` s from ``start``, settling to ``level`` in
    ``settle`` s and held until ``end``, where it dies in 0.2 s."""
    env = np.where(t < start + rise, peak * np.clip((t - start) / rise, 0.0, 1.0),
                   level + (peak - level) * np.exp(-(t - start - rise) / (settle / 3)))
    env = np.where(t > end, env * np.exp(-np.clip(t - end, 0.0, 5.0) / 0.05), env)
    return env * np.sin(2 * math.pi * F * t)


THRESHOLDS = {"wheel_speed": 0.5, "swingarm_angle": 2e-5}
"""the wheel speed's is the node's default; the swingarm angle's for these signals"""


def one(name, t, x, unit):
    settings = DetectorSettings(thresholds=THRESHOLDS)
    return observe_chatter({name: (t, x, unit)}, settings).signals[name]


def test_a_limit_cycle_after_an_overshoot_is_chatter_not_a_transient():
    t, n = quiet(15.0, 0.002, seed=1)
    # 57 dB over the quiet level, overshooting to twice the level it then holds
    x = n + limit_cycle(t, 4.6, 12.0, peak=3.0, level=1.2)
    sc = one("wheel_speed", t, x, "rad/s")
    assert 20 * math.log10(sc.peak_amplitude / sc.quiet_level) > 50.0
    assert sc.transients == ()
    [(a, b)] = sc.intervals
    assert a == pytest.approx(4.6, abs=0.6)
    assert b == pytest.approx(12.0, abs=0.6)


def test_a_limit_cycle_lasting_to_the_end_of_the_signal_is_chatter():
    t, n = quiet(12.0, 0.002, seed=2)
    sc = one("wheel_speed", t, n + limit_cycle(t, 9.5, 99.0, peak=3.0, level=1.0),
             "rad/s")
    assert sc.transients == ()
    [(a, b)] = sc.intervals
    assert a == pytest.approx(9.5, abs=0.6)
    assert b == pytest.approx(t[-1], abs=0.3)


def test_a_beating_oscillation_is_chatter():
    t, n = quiet(12.0, 2e-5, seed=3)
    beat = np.where(t > 3.0, 1e-3 * (0.6 + 0.4 * np.cos(2 * math.pi * 0.7 * t)), 0.0)
    sc = one("swingarm_angle", t, n + beat * np.sin(2 * math.pi * F * t), "rad")
    assert sc.transients == ()
    assert len(sc.intervals) == 1


@pytest.mark.parametrize("decay", [1.0, 2.0, 4.0])
def test_a_stable_mode_ringing_down_is_a_transient_even_when_it_lasts(decay):
    # decay 1 1/s: a driveline with damping ratio 0.8 %, above the threshold for 4.6 s
    t, n = quiet(15.0, 2e-5, seed=4)
    ring = np.where(t > 3.0, 2e-3 * np.exp(-decay * (t - 3.0)), 0.0)
    sc = one("swingarm_angle", t, n + ring * np.sin(2 * math.pi * F * t), "rad")
    assert sc.intervals == ()
    [(a, b)] = sc.transients
    assert b - a > 0.9 * math.log(2e-3 / sc.threshold) / decay


def test_sustain_is_judged_on_the_stretch_not_only_the_first_second():
    # the same overshoot, judged only one min_duration_s after its start, would fail
    settings = DetectorSettings()
    t, n = quiet(15.0, 0.002, seed=5)
    x = n + limit_cycle(t, 4.6, 12.0, peak=3.0, level=1.2)
    sc = observe_chatter({"wheel_speed": (t, x, "rad/s")}, settings).signals["wheel_speed"]
    a = sc.intervals[0][0]
    first = (sc.t_s >= a) & (sc.t_s <= a + settings.min_duration_s)
    assert sc.amplitude[first][-1] < settings.sustain_ratio * np.max(sc.amplitude[first])
