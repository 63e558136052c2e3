"""The bag analysis's chatter risk: what it rests on, and the node's risk on the same cycles.

A motorcycle parameter file without any ``sd``: the offline cycles (the arrays, then the
node's state) must give the node's own OnlineAnalyzer risk at every cycle, a probability from
the inputs' sds; summary.json and the results bag's diagnostics say what the risk rests on;
with the input sds at 0 as well, the risk is the plain verdict and the basis says so.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader

import chatter_monitor.bag.cycle_runner as cycle_runner
from chatter_monitor.bag import analyse_bag
from chatter_monitor.bag.pipeline import AnalysisSettings, run_session
from chatter_monitor.bag.results import DIAGNOSTICS_TOPIC
from chatter_monitor.config_paths import config_file, reference_parameters_path
from chatter_monitor.model import load_parameters
from chatter_monitor.model.risk import risk_basis
from chatter_monitor.online import OnlineAnalyzer


def _without_sd(path):
    """The reference motorcycle file with every ``{value, sd}`` reduced to its value."""
    data = yaml.safe_load(reference_parameters_path().read_text())

    def plain(section):
        return {k: (v["value"] if isinstance(v, dict) and "value" in v
                    else plain(v) if isinstance(v, dict) else v) for k, v in section.items()}

    path.write_text(yaml.safe_dump(plain(data)))
    return path


def _node_file(path, **values):
    """The bundled node parameter file with some values changed (dotted names)."""
    data = yaml.safe_load(config_file("chatter_monitor.yaml").read_text())
    for name, value in values.items():
        section = data["/**"]["ros__parameters"]
        *parents, leaf = name.split(".")
        for key in parents:
            section = section.setdefault(key, {})
        section[leaf] = value
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def no_sd(tmp_path_factory):
    return _without_sd(tmp_path_factory.mktemp("params") / "no_sd.yaml")


def test_without_parameter_sds_the_block_cycles_give_the_node_s_risk(
        chatter_bag, no_sd, monkeypatch):
    settings = AnalysisSettings.load(params_path=no_sd)
    seen = []  # every cycle's input, as the block cycles were given it
    queue = cycle_runner.BlockCycles.cycle
    monkeypatch.setattr(cycle_runner.BlockCycles, "cycle",
                        lambda self, inp: (seen.append(inp), queue(self, inp)))
    run = run_session(chatter_bag, settings)
    config = settings.config
    node = OnlineAnalyzer(run.parameters.params, risk_every=int(config["analysis.risk_every"]),
                          speed_range=config.speed_range, input_sd=config.input_sd)
    risks = run.column("chatter_risk")
    assert len(seen) == len(risks) > 100
    for got, inp in zip(risks.tolist(), seen, strict=True):
        want = node.cycle(inp.estimate).chatter_risk
        assert (math.isnan(got) and math.isnan(want)) or abs(got - want) <= 1e-9, (got, want)
    analysed = risks[~np.isnan(risks)]
    # a probability, not a step: the painted session crosses the boundary
    assert np.any((analysed > 0.01) & (analysed < 0.99))


def _basis_values(results_dir):
    with AnyReader([results_dir]) as r:
        return {kv.value for c, _, raw in r.messages() if c.topic == DIAGNOSTICS_TOPIC
                for kv in r.deserialize(raw, c.msgtype).status[0].values
                if kv.key == "chatter risk basis"}


def test_the_report_says_what_the_risk_rests_on(chatter_bag, no_sd, tmp_path):
    p = load_parameters(no_sd)
    settings = AnalysisSettings.load(params_path=no_sd)
    out = tmp_path / "inputs_only"
    assert analyse_bag(chatter_bag, out, settings, figures=False).exit_code == 0
    basis = json.loads((out / "summary.json").read_text())["prediction"]["chatter_risk_basis"]
    assert basis == {"basis": risk_basis(p, settings.config.input_sd), "parameters": {},
                     "inputs": settings.config.input_sd}
    assert basis["basis"].startswith("input sd only (6 quantities)")
    seen = _basis_values(out / "results")
    assert basis["basis"] in seen
    assert seen <= {basis["basis"], ""}  # "": a cycle without a risk (not analysed)

    zero = _node_file(tmp_path / "node.yaml",
                      **{f"risk.input_sd.{q}": 0.0 for q in settings.config.input_sd})
    settings = AnalysisSettings.load(zero, params_path=no_sd)
    out = tmp_path / "none"
    assert analyse_bag(chatter_bag, out, settings, figures=False).exit_code == 0
    summary = json.loads((out / "summary.json").read_text())
    basis = summary["prediction"]["chatter_risk_basis"]
    assert basis["basis"].startswith("none")
    assert basis["inputs"] == {}
    with (out / "timeline.csv").open() as f:
        header = f.readline().strip().split(",")
        risks = np.genfromtxt(f, delimiter=",", usecols=header.index("chatter_risk"))
    assert set(risks[~np.isnan(risks)].tolist()) <= {0.0, 1.0}
    assert summary["prediction"]["max_chatter_risk"]["value"] == 1.0
