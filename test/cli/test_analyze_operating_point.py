"""chatter_analyze --operating-point, run as the installed executable `ros2 run` resolves."""

import contextlib
import io
import json
import subprocess
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_prefix

from chatter_monitor.cli.analyze import main
from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.model import (
    analyse,
    load_operating_point,
    load_parameters,
)

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples" / "operating_points"


def _run(*args: str) -> subprocess.CompletedProcess:
    prefix = Path(get_package_prefix("chatter_monitor"))
    exe = prefix / "lib" / "chatter_monitor" / "chatter_analyze"
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=60,
                          check=False)


def test_json_report_has_the_documented_keys_and_the_cores_numbers():
    op_file = EXAMPLES / "region_start.yaml"
    result = _run("--operating-point", str(op_file), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["stable"] is True
    direct = analyse(load_operating_point(op_file), load_parameters(reference_parameters_path()))
    for name in ("bounce", "rear_hop", "driveline"):
        mode = report["modes"][name]
        assert set(mode) >= {"frequency_hz", "damping_ratio", "real_part", "eigenvector"}
        assert set(mode["eigenvector"]) == {"alpha", "theta", "phi"}
        expected = direct.modes.by_name(name)
        assert mode["frequency_hz"] == pytest.approx(expected.frequency_hz, rel=1e-12)
        assert mode["real_part"] == pytest.approx(expected.real_part, rel=1e-12)


def test_end_of_the_region_is_reported_unstable():
    result = _run("--operating-point", str(EXAMPLES / "region_end.yaml"), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["stable"] is False
    assert report["modes"]["driveline"]["real_part"] > 0.0


def test_human_readable_report_names_modes_and_verdict():
    result = _run("--operating-point", str(EXAMPLES / "region_end.yaml"))
    assert result.returncode == 0, result.stderr
    for word in ("bounce", "rear_hop", "driveline", "UNSTABLE"):
        assert word in result.stdout


def test_bad_operating_point_file_names_the_key_and_exits_2(tmp_path):
    data = yaml.safe_load((EXAMPLES / "region_start.yaml").read_text())
    del data["fz"]
    bad = tmp_path / "op.yaml"
    bad.write_text(yaml.safe_dump(data))
    result = _run("--operating-point", str(bad))
    assert result.returncode == 2
    assert "fz" in result.stderr
    assert str(bad) in result.stderr
    data["fz"] = "heavy"
    bad.write_text(yaml.safe_dump(data))
    result = _run("--operating-point", str(bad))
    assert result.returncode == 2
    assert "'fz'" in result.stderr


def test_bad_parameter_file_names_the_key_and_exits_2(tmp_path):
    data = yaml.safe_load(reference_parameters_path().read_text())
    data["k_c"] = -1.0
    bad = tmp_path / "bike.yaml"
    bad.write_text(yaml.safe_dump(data))
    result = _run("--operating-point", str(EXAMPLES / "region_start.yaml"), "--params", str(bad))
    assert result.returncode == 2
    assert "k_c" in result.stderr
    assert "-1.0" in result.stderr


def test_missing_file_exits_2():
    result = _run("--operating-point", "/nonexistent/op.yaml")
    assert result.returncode == 2
    assert "cannot read" in result.stderr


def test_json_report_has_the_analyses_keys():
    result = _run("--operating-point", str(EXAMPLES / "region_end.yaml"), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["routh_hurwitz_stable"] is False
    assert report["critical_speed"] < report["operating_point"]["speed"]
    assert report["speed_margin"] == pytest.approx(
        report["critical_speed"] - report["operating_point"]["speed"])
    values = list(report["sensitivities"].values())
    assert [abs(v) for v in values] == sorted((abs(v) for v in values), reverse=True)
    assert {"phase_x_deg", "phase_y_deg"} <= set(report["energy"])
    assert 0.5 < report["chatter_risk"] <= 1.0
    lo, hi = report["risk"]["real_part_band"]
    assert lo < report["modes"]["driveline"]["real_part"] < hi


def test_no_crossing_gives_a_null_critical_speed(tmp_path):
    op = tmp_path / "loaded.yaml"
    op.write_text("speed: 40.0\nroll: 0.0\nfx: -900.0\nfy: 0.0\nfz: -1500.0\n")
    result = _run("--operating-point", str(op), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["critical_speed"] is None
    assert report["speed_margin"] is None
    assert report["critical_speed_search"]["result"] == "stable_throughout"
    human = _run("--operating-point", str(op)).stdout
    assert "none in" in human


def test_absurd_but_finite_input_is_refused_not_a_traceback(tmp_path):
    op = tmp_path / "absurd.yaml"
    op.write_text("speed: 1.0e+308\nroll: 0.1\nfx: -40.0\nfy: 10.0\nfz: -150.0\n")
    result = _run("--operating-point", str(op))
    assert result.returncode == 2
    assert "cannot analyse" in result.stderr
    assert "Traceback" not in result.stderr


def test_upright_without_side_force_has_no_lateral_phase(tmp_path):
    op = tmp_path / "upright.yaml"
    op.write_text("speed: 40.0\nroll: 0.0\nfx: -300.0\nfy: 0.0\nfz: -1500.0\n")
    result = _run("--operating-point", str(op), "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["energy"]["phase_y_deg"] is None


def test_change_applies_to_the_one_point_report_too():
    op = str(Path(__file__).resolve().parents[2] / "examples/operating_points/region_end.yaml")
    plain, changed = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(plain):
        assert main(["--operating-point", op, "--json"]) == 0
    with contextlib.redirect_stdout(changed):
        assert main(["--operating-point", op, "--json", "--change", "c_s=1500"]) == 0
    a, b = json.loads(plain.getvalue()), json.loads(changed.getvalue())
    assert b["changes"] == {"c_s": 1500.0}
    assert a["modes"]["driveline"]["real_part"] != b["modes"]["driveline"]["real_part"]
