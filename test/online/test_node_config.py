import pytest
import yaml

from chatter_monitor.config_paths import config_file
from chatter_monitor.node_config import (
    PARAMETERS,
    check_value,
    config_from_values,
    load_node_config,
)


def test_bundled_parameter_file_lists_every_parameter_at_its_default():
    data = yaml.safe_load(config_file("chatter_monitor.yaml").read_text())
    params = data["/**"]["ros__parameters"]

    def lookup(name):
        node = params
        for part in name.split("."):
            node = node[part]
        return node

    for spec in PARAMETERS:
        assert lookup(spec.name) == spec.default, spec.name
    assert load_node_config().values == config_from_values({}).values


def test_inputs_default_to_the_documented_topics():
    config = load_node_config()
    topics = {i.role: (i.topic, i.type_name) for i in config.inputs}
    assert topics == {
        "speed": ("/vehicle/speed", "geometry_msgs/msg/TwistStamped"),
        "roll": ("/vehicle/imu", "sensor_msgs/msg/Imu"),
        "suspension": ("/rear_suspension/joint_states", "sensor_msgs/msg/JointState"),
        "tyre_force": ("/rear_tyre/wrench", "geometry_msgs/msg/WrenchStamped"),
    }
    assert config["rate_hz"] == 50.0


@pytest.mark.parametrize(("name", "value", "why"), [
    ("rate_hz", 0.0, "outside"),
    ("rate_hz", "fast", "must be a number"),
    ("qos.depth", 2.5, "integer"),
    ("qos.reliability", "sometimes", "one of"),
    ("no_such", 1, "unknown"),
    ("thresholds.warn_chatter_risk", float("nan"), "finite"),
])
def test_bad_values_are_refused_with_a_reason(name, value, why):
    assert why in check_value(name, value)
    with pytest.raises(ValueError, match=why):
        config_from_values({name: value})


def test_node_section_overrides_the_wildcard(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({
        "/**": {"ros__parameters": {"rate_hz": 20.0}},
        "chatter_monitor": {"ros__parameters": {"rate_hz": 100.0,
                                                "inputs": {"wheel_speed": {"topic": "/w"}}}},
    }))
    config = load_node_config(path)
    assert config["rate_hz"] == 100.0
    assert [i.role for i in config.inputs][-1] == "wheel_speed"


def test_unreadable_parameter_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        load_node_config(tmp_path / "absent.yaml")


def test_the_observed_mode_parameters_make_the_estimator_settings():
    config = config_from_values({"observed_mode.window_s": 2.0,
                                 "observed_mode.band_min_hz": 16.0,
                                 "observed_mode.channels": " wheel_speed , fz ",
                                 "observed_mode.ar_order": 8})
    settings = config.observed_mode
    assert (settings.window_s, settings.band_hz, settings.channels, settings.ar_order) == (
        2.0, (16.0, 22.0), ("wheel_speed", "fz"), 8)
    # the verdict compares the model over the same window
    assert config.thresholds.observed_window_s == 2.0


@pytest.mark.parametrize(("values", "why"), [
    ({"observed_mode.band_min_hz": 23.0}, "band_hz"),
    ({"observed_mode.band_max_hz": 60.0}, "sample_hz"),
    ({"observed_mode.channels": "wheel_speed,torque"}, "unknown channel torque"),
    ({"observed_mode.channels": " , "}, "at least one channel"),
    ({"observed_mode.ar_order": 1}, "outside"),
])
def test_observed_mode_settings_that_do_not_fit_are_refused_naming_them(values, why):
    with pytest.raises(ValueError, match=why):
        config_from_values(values)
