"""The node's ROS parameters, in process: descriptors from the schema, runtime validation.

The node is built in a context of the test's own (no spinning, no DDS traffic needed); the
real-process tests check the same behaviour over the parameter services.
"""

from __future__ import annotations

import math

import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.parameter import Parameter

from chatter_monitor.config_paths import config_file, reference_parameters_path
from chatter_monitor.node_config import PARAMETERS, NodeConfigError, load_node_config
from chatter_monitor.ros.node import ChatterMonitorNode, input_qos, message_class
from chatter_monitor.ros.parameters import is_read_only


@pytest.fixture
def make_node(domain_id):
    """Build ChatterMonitorNode in a fresh context initialised with ``args``."""
    made = []

    def make(*args):
        context = Context()
        rclpy.init(context=context, domain_id=domain_id, args=["test", *args])
        made.append((context, None))
        node = ChatterMonitorNode(context=context)
        made[-1] = (context, node)
        return node

    try:
        yield make
    finally:
        for context, node in made:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=context)


def test_every_parameter_is_declared_with_its_description_and_range(make_node):
    node = make_node()
    for spec in PARAMETERS:
        [d] = node.describe_parameters([spec.name])
        assert d.description == spec.description
        assert node.get_parameter(spec.name).value == spec.default
        if spec.lo is not None:
            ranges = d.integer_range if isinstance(spec.default, int) else d.floating_point_range
            assert len(ranges) == 1, spec.name
            assert (ranges[0].from_value, ranges[0].to_value) == (spec.lo, spec.hi)
        else:
            assert not d.integer_range
            assert not d.floating_point_range
        if spec.choices:
            assert all(c in d.additional_constraints for c in spec.choices)
        assert d.read_only == is_read_only(spec.name)
    assert node.has_parameter("use_sim_time")


def test_the_bundled_parameter_file_loads_as_the_offline_tools_read_it(make_node):
    node = make_node("--ros-args", "--params-file", str(config_file("chatter_monitor.yaml")))
    assert dict(node.config.values) == dict(load_node_config().values)


def test_a_params_file_and_the_command_line_set_values(make_node, tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({"chatter_monitor": {"ros__parameters": {
        "hardware_id": "bike_7", "thresholds": {"warn_speed_margin": 15.0}}}}))
    node = make_node("--ros-args", "--params-file", str(path), "-p", "rate_hz:=25.0")
    assert node.config["hardware_id"] == "bike_7"
    assert node.config.thresholds.warn_speed_margin == 15.0
    assert node.config["rate_hz"] == 25.0
    assert node._cycle_timer.timer_period_ns == 40_000_000


@pytest.mark.parametrize(("name", "value", "says"), [
    ("rate_hz", 1000.0, "out of range"),
    ("rate_hz", 20, "Wrong parameter type"),
    ("analysis.risk_every", 0, "out of range"),
    ("thresholds.warn_chatter_risk", math.nan, "out of range"),
    ("analysis.speed_min", 100.0, "must be below"),  # speed_max is 90 here
    ("inputs.speed.topic", "/other", "read-only"),
    ("estimator.cutoff_hz", 3.0, "read-only"),
    ("observed_mode.window_s", 2.0, "read-only"),
    ("motorcycle_params", "/no/such/bike.yaml", "/no/such/bike.yaml"),
])
def test_a_bad_runtime_value_is_rejected_with_a_reason_and_changes_nothing(
        make_node, name, value, says):
    node = make_node("--ros-args", "-p", "analysis.speed_max:=90.0")
    before = dict(node.config.values)
    analyzer_params = node._analyzer.params
    [result] = node.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    assert says in result.reason
    assert dict(node.config.values) == before
    assert node.get_parameter(name).value == before[name]
    assert node._analyzer.params is analyzer_params


def test_a_set_of_changes_applies_as_a_whole_or_not_at_all(make_node):
    node = make_node()
    result = node.set_parameters_atomically([
        Parameter("thresholds.warn_speed_margin", value=20.0),
        Parameter("rate_hz", value=0.1)])
    assert not result.successful
    assert node.config.thresholds.warn_speed_margin == 10.0


def test_good_runtime_values_take_effect(make_node):
    node = make_node()
    mode_estimator = node._dispatcher.mode_estimator
    result = node.set_parameters_atomically([
        Parameter("thresholds.warn_speed_margin", value=20.0),
        Parameter("thresholds.observed_chatter_amplitude", value=0.8),
        Parameter("rate_hz", value=25.0),
        Parameter("diagnostics_period", value=0.5),
        Parameter("analysis.risk_every", value=3),
        Parameter("inputs.suspension.offset", value=0.01),
        Parameter("inputs.tyre_force.timeout", value=0.2)])
    assert result.successful, result.reason
    assert node._health.thresholds.warn_speed_margin == 20.0
    assert node._health.thresholds.observed_chatter_amplitude == 0.8
    assert node._health.thresholds.observed_window_s == node.config.observed_mode.window_s
    # a new dispatcher for the new offset, the observed mode's window going on in it
    assert node._dispatcher.mode_estimator is mode_estimator
    assert node._cycle_timer.timer_period_ns == 40_000_000
    assert node._diagnostics_timer.timer_period_ns == 500_000_000
    assert node._analyzer.risk_every == 3
    assert node._dispatcher.input("suspension").options["offset"] == 0.01
    assert node._dispatcher.timeouts()["tyre_force"] == 0.2


def test_a_new_motorcycle_file_is_loaded_without_a_restart(make_node, tmp_path):
    node = make_node()
    data = yaml.safe_load(reference_parameters_path().read_text())
    data["k_c"] = 500.0e3
    path = tmp_path / "softer_chain.yaml"
    path.write_text(yaml.safe_dump(data))
    [result] = node.set_parameters([Parameter("motorcycle_params", value=str(path))])
    assert result.successful, result.reason
    assert node._analyzer.params.k_c == 500.0e3
    assert node.motorcycle_path == path


def test_a_corrupt_motorcycle_file_is_rejected_naming_the_key(make_node, tmp_path):
    node = make_node()
    data = yaml.safe_load(reference_parameters_path().read_text())
    data["k_c"] = -1.0
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    [result] = node.set_parameters([Parameter("motorcycle_params", value=str(path))])
    assert not result.successful
    assert str(path) in result.reason
    assert "'k_c'" in result.reason
    assert node.motorcycle_path == reference_parameters_path()


@pytest.mark.parametrize(("args", "says"), [
    (("-p", "motorcycle_params:=/no/such/bike.yaml"), "/no/such/bike.yaml"),
    (("-p", "inputs.roll.type:=sensor_msgs/msg/JointState"), "no adapter for roll"),
    (("-p", "qos.reliability:=sometimes"), "qos.reliability"),
    (("-p", "estimator.order:=2.0"), "must be an integer"),
    (("-p", "analysis.speed_min:=100.0", "-p", "analysis.speed_max:=50.0"), "speed_min"),
])
def test_bad_start_values_raise_naming_the_problem(make_node, args, says):
    with pytest.raises(NodeConfigError, match=says):
        make_node("--ros-args", *args)


def test_message_classes_come_from_the_type_names():
    from geometry_msgs.msg import TwistStamped

    assert message_class("geometry_msgs/msg/TwistStamped") is TwistStamped
    assert message_class("geometry_msgs/TwistStamped") is TwistStamped
    with pytest.raises(NodeConfigError, match="cannot be imported"):
        message_class("no_such_msgs/msg/Thing")
    with pytest.raises(NodeConfigError, match="pkg/msg/Name"):
        message_class("Thing")


def test_inputs_use_sensor_data_qos_by_default():
    from rclpy.qos import ReliabilityPolicy, qos_profile_sensor_data

    qos = input_qos("best_effort", 10)
    assert qos.reliability == qos_profile_sensor_data.reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos.durability == qos_profile_sensor_data.durability
    assert qos.depth == 10
    assert input_qos("reliable", 3).reliability == ReliabilityPolicy.RELIABLE
