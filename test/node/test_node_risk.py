"""The installed node's chatter risk over real DDS: what it rests on, and the inputs' sds.

A motorcycle parameter file without any ``sd``: the node's risk is still a probability (from
the inputs' sds, ``risk.input_sd.*``), the one the core computes, and its diagnostics say so;
with every input sd set to 0 at run time the risk is the plain verdict and the basis says that.
"""

from __future__ import annotations

import math

import pytest
import yaml
from node_harness import DISCOVERY_TIMEOUT_S, Feeder, with_yaw_rate
from test_node_process import latest_figures, wait_for_more_figures

from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.model import load_parameters
from chatter_monitor.model.risk import chatter_risk, risk_basis
from chatter_monitor.node_config import load_node_config

INPUT_SD = load_node_config().input_sd


def _without_sd(path):
    """The reference motorcycle file with every ``{value, sd}`` reduced to its value."""
    data = yaml.safe_load(reference_parameters_path().read_text())

    def plain(section):
        return {k: (v["value"] if isinstance(v, dict) and "value" in v
                    else plain(v) if isinstance(v, dict) else v) for k, v in section.items()}

    path.write_text(yaml.safe_dump(plain(data)))
    return path


def _next_diagnostic(ros, since):
    return ros.wait_for(lambda: next(iter(ros.diagnostics_since(since)), None), 30.0,
                        "a diagnostic")


def test_without_parameter_sds_the_inputs_make_the_risk_a_probability(
        ros, start_node, region, tmp_path):
    path = _without_sd(tmp_path / "no_sd.yaml")
    p = load_parameters(path)
    assert not p.sd
    # the region point nearest the boundary (Re ~ -0.02 1/s): the risk is near 0.5
    op = with_yaw_rate(min(region.points, key=lambda o: abs(
        chatter_risk(o, p).real_part)), p)
    expected = chatter_risk(op, p, input_sd=INPUT_SD)
    assert 0.05 < expected.chatter_risk < 0.95

    node = start_node({"rate_hz": 20.0, "motorcycle_params": str(path)})
    Feeder(ros, op)
    # past the estimator's settling (its cycles publish NaN figures): a first risk
    ros.wait_for(lambda: ros.figure_count("chatter_risk") > 0
                 and math.isfinite(latest_figures(ros)["chatter_risk"]),
                 DISCOVERY_TIMEOUT_S, "a first risk")
    wait_for_more_figures(ros, 3)
    assert latest_figures(ros)["chatter_risk"] == pytest.approx(expected.chatter_risk,
                                                                rel=1e-6)
    d = _next_diagnostic(ros, len(ros.diagnostics_since(0)))
    assert d.values["chatter risk basis"] == risk_basis(p, INPUT_SD)
    assert d.values["chatter risk basis"].startswith("input sd only")
    assert d.number("chatter risk (probability)") == pytest.approx(expected.chatter_risk,
                                                                   rel=1e-6)

    # every input sd to 0 at run time: nothing left to spread the verdict
    results = ros.set_parameters(**{f"risk__input_sd__{q}": 0.0 for q in INPUT_SD})
    assert all(r.successful for r in results), [r.reason for r in results]
    verdict = 1.0 if expected.real_part > 0.0 else 0.0
    ros.wait_for(lambda: latest_figures(ros)["chatter_risk"] == verdict, 30.0,
                 "the plain verdict")
    d = _next_diagnostic(ros, len(ros.diagnostics_since(0)))
    assert d.values["chatter risk basis"].startswith("none")
    assert d.number("chatter risk (probability)") == verdict

    # the start-up log says it too, once
    assert node.log.count(f"chatter risk basis: {risk_basis(p, INPUT_SD)}") == 1, node.log

    # and a bad one is refused, naming it
    [bad] = ros.set_parameters(risk__input_sd__fz=-1.0)
    assert not bad.successful
    assert "risk.input_sd.fz" in bad.reason
