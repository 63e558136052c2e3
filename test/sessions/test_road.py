"""The road: an ISO 8608 profile by harmonic superposition, the distance it is read at, the
road in eq (6), the drive-torque ripple, and the manoeuvre file's ``road:`` section."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import butter, sosfiltfilt, welch
from sessions_support import SHORT, write_manoeuvre

from chatter_monitor.model import geometry
from chatter_monitor.model.equations import SteadyInputs, contact_forces, generalised_forces
from chatter_monitor.model.simulate import Constant, PiecewiseLinear, SimulationInputs
from chatter_monitor.sessions.drive import (
    manoeuvre_inputs,
    simulate_manoeuvre,
    waypoint_equilibria,
)
from chatter_monitor.sessions.errors import ManoeuvreError
from chatter_monitor.sessions.manoeuvre import load_manoeuvre, load_setup_parameters
from chatter_monitor.sessions.path import ManoeuvrePath
from chatter_monitor.sessions.road import (
    ISO_8608_CLASSES,
    DistanceTravelled,
    RoadSpec,
    TorqueRipple,
    TorqueRippleSpec,
    road_spec_from_mapping,
)

SPEC = RoadSpec(gd_n0=4e-8, n_min=0.15, n_max=1.0, seed=3)


def test_profile_has_the_iso_8608_psd_over_its_band():
    profile = SPEC.profile()
    # the harmonics' power is the PSD's integral, band by band and over the whole band
    assert 0.5 * np.sum(profile.amplitudes**2) == pytest.approx(
        quad(lambda n: float(SPEC.psd(n)), SPEC.n_min, SPEC.n_max)[0], rel=1e-9)
    assert np.all((profile.wavenumbers >= SPEC.n_min) & (profile.wavenumbers <= SPEC.n_max))
    # a periodogram of the profile along 2 km follows Gd(n) = Gd(n0) (n / n0)^-2
    ds = 0.05
    s = np.arange(0.0, 2000.0, ds)
    h = profile.elevations(s)
    n, gd = welch(h, fs=1.0 / ds, nperseg=4096)
    inside = (n > 1.3 * SPEC.n_min) & (n < 0.8 * SPEC.n_max)
    slope, intercept = np.polyfit(np.log(n[inside] / 0.1), np.log(gd[inside]), 1)
    assert slope == pytest.approx(-2.0, abs=0.15)
    assert math.exp(intercept) == pytest.approx(SPEC.gd_n0, rel=0.25)
    assert np.std(h) == pytest.approx(profile.rms, rel=0.05)


def test_profile_is_seeded_and_its_slope_exact():
    a, b = SPEC.profile(), SPEC.profile()
    assert np.array_equal(a.phases, b.phases)
    assert np.array_equal(a.wavenumbers, b.wavenumbers)
    other = RoadSpec(gd_n0=SPEC.gd_n0, n_min=SPEC.n_min, n_max=SPEC.n_max, seed=4).profile()
    assert not np.allclose(other.elevations([1.0, 2.0, 3.0]), a.elevations([1.0, 2.0, 3.0]))
    step = 1e-4
    for s in (0.0, 17.3, 401.9):
        central = (a.elevation(s + step) - a.elevation(s - step)) / (2 * step)
        assert a.slope(s) == pytest.approx(central, rel=1e-6, abs=1e-12)


def test_distance_is_the_exact_integral_of_the_speed():
    speed = PiecewiseLinear((0.0, 0.4, 1.0, 2.5), (70.0, 69.0, 66.0, 66.5))
    distance = DistanceTravelled(speed)
    assert distance(0.0) == 0.0
    for t in (0.1, 0.4, 0.77, 2.5, 3.0):
        assert distance(t) == pytest.approx(quad(speed, 0.0, t, points=speed.times)[0],
                                            rel=1e-12)


def test_the_road_raises_the_ground_of_eq_6(tmp_path):
    """A road h under the tyre deflects it by h more: F_z changes by -k_z h, eq (11)."""
    m = load_manoeuvre(_short_with_road(None, tmp_path))
    p = load_setup_parameters(m.setup, m.source)
    path = ManoeuvrePath(m.times, waypoint_equilibria(m, p))
    smooth = manoeuvre_inputs(m, path, p)
    assert smooth.road == Constant(0.0)  # no road section: a smooth circuit
    h = 2.0e-4
    raised = SimulationInputs(**{**vars(smooth), "road": Constant(h)})
    t = 0.3
    u0, u1 = smooth.at(t), raised.at(t)
    assert u1.z_f == u0.z_f - h
    q, qd = (0.24, 0.0, 0.15), (0.0, 0.0, 0.0)
    assert geometry.penetration(q[0], q[2], u1.z_f, p) == pytest.approx(
        geometry.penetration(q[0], q[2], u0.z_f, p) + h, abs=1e-15)
    fz0, fz1 = contact_forces(q, qd, u0, p)[2], contact_forces(q, qd, u1, p)[2]
    assert fz1 - fz0 == pytest.approx(-p.k_z * h, rel=1e-9)


def test_a_torque_ripple_turns_the_wheel_alone(tmp_path):
    p = load_setup_parameters(load_manoeuvre(_short_with_road(None, tmp_path)).setup, "short")
    ripple = TorqueRipple(TorqueRippleSpec(3.0, frequency_hz=19.0), seed=0)
    assert ripple(1.0 / 76.0) == pytest.approx(3.0)  # a quarter period: the peak
    assert ripple.rate(0.0) == pytest.approx(3.0 * 2 * math.pi * 19.0)
    band = TorqueRipple(TorqueRippleSpec(3.0, band_hz=(17.0, 22.0), harmonics=50), seed=0)
    t = np.arange(0.0, 200.0, 1e-3)
    samples = np.array([band(x) for x in t[::7]])
    assert np.sqrt(np.mean(samples**2)) == pytest.approx(3.0 / math.sqrt(2.0), rel=0.05)
    u = SteadyInputs(V_fx=60.0, V_fy=0.0, Omega_fz=0.0, omega_s=200.0, z_f=0.7, delta=1.0,
                     l_fc=0.0, alpha_s0=0.2, phi_f0=0.0)
    q, qd = (0.2, 0.0, 0.1), (0.0, 0.0, 0.0)
    base = generalised_forces(q, qd, u, p).total()
    driven = generalised_forces(q, qd, SteadyInputs(**{**vars(u), "M_drive": 5.0}), p).total()
    assert driven - base == pytest.approx([0.0, 5.0, 0.0], abs=1e-9)


def _short_with_road(road, folder, **changes):
    """The tests' short manoeuvre with this ``road:`` section (None: none), in ``folder``."""
    data = copy.deepcopy(SHORT)
    data.update(changes)
    if road is not None:
        data["road"] = road
    return write_manoeuvre(folder, data)


def _band_rms(t, x, lo=17.0, hi=22.0):
    fs = 1.0 / (t[1] - t[0])
    return float(np.sqrt(np.mean(sosfiltfilt(butter(4, [lo, hi], btype="band", fs=fs,
                                                     output="sos"), x)[t > 0.3] ** 2)))


def test_a_road_excited_session_rings_in_the_driveline_band(tmp_path):
    """The short turn ridden smooth and on the bundled sessions' road: the 17-22 Hz ringing."""
    rings = {}
    road = {"gd_n0": 4.0e-8, "n_min": 0.15, "n_max": 1.0, "seed": 5}
    for label, section in (("smooth", None), ("road", road)):
        m = load_manoeuvre(_short_with_road(section, tmp_path / label, duration=0.8))
        p = load_setup_parameters(m.setup, m.source)
        path = ManoeuvrePath(m.times, waypoint_equilibria(m, p))
        t = np.arange(0.0, 0.8, 0.002)
        r = simulate_manoeuvre(path, manoeuvre_inputs(m, path, p), p, t, 0.8)
        rings[label] = (_band_rms(t, r.wheel_speed), _band_rms(t, r.fz), r)
    # well above the wheel speed sensor's noise in the band (0.02 rad/s at 500 Hz: 0.003)
    assert rings["road"][0] > 10 * 0.02 * math.sqrt(10.0 / 500.0)
    assert rings["road"][0] > 30 * rings["smooth"][0]
    assert rings["road"][1] > 1.0  # N
    assert not rings["road"][2].airborne.any()


@pytest.mark.parametrize(("section", "key"), [
    ({"n_min": 0.1, "n_max": 1.0}, "road"),  # neither class nor gd_n0
    ({"class": "A", "gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0}, "road"),
    ({"class": "Z", "n_min": 0.1, "n_max": 1.0}, "road.class"),
    ({"gd_n0": -1e-6, "n_min": 0.1, "n_max": 1.0}, "road.gd_n0"),
    ({"gd_n0": 1e-6, "n_min": 1.0, "n_max": 0.5}, "road.n_max"),
    ({"gd_n0": 1e-6, "n_max": 0.5}, "road.n_min"),
    ({"gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0, "rough": 1}, "road.rough"),
    ({"gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0, "harmonics": 0}, "road.harmonics"),
    ({"gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0,
      "torque_ripple": {"amplitude": 1.0}}, "road.torque_ripple"),
    ({"gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0,
      "torque_ripple": {"amplitude": 1.0, "frequency_hz": 19.0, "band_hz": [17, 22]}},
     "road.torque_ripple"),
    ({"gd_n0": 1e-6, "n_min": 0.1, "n_max": 1.0,
      "torque_ripple": {"amplitude": 1.0, "band_hz": [22, 17]}}, "road.torque_ripple.band_hz"),
])
def test_a_bad_road_section_is_named(tmp_path, section, key):
    with pytest.raises(ManoeuvreError, match=f"short_turn.yaml.*{key.replace('.', '[.]')}"):
        load_manoeuvre(_short_with_road(section, tmp_path))


def test_road_classes_and_the_record():
    spec = road_spec_from_mapping({"class": "b", "n_min": 0.011, "n_max": 2.83,
                                   "torque_ripple": {"amplitude": 2.0, "band_hz": [17, 22]}},
                                  "here")
    assert spec is not None
    assert spec.road_class == "B"
    assert spec.gd_n0 == ISO_8608_CLASSES["B"] == 4 * ISO_8608_CLASSES["A"]
    record = spec.to_dict()
    assert (record["class"], record["waviness"], record["n0"]) == ("B", 2.0, 0.1)
    assert record["torque_ripple"] == {"amplitude": 2.0, "band_hz": [17.0, 22.0],
                                       "harmonics": 200}
    assert road_spec_from_mapping(None, "here") is None
