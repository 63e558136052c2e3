"""The replay tests' ROS environment: a domain of their own, discovery on loopback only."""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "bags" / "braking_turn_chatter"
DOMAIN_ID = "47"
"""ROS_DOMAIN_ID of every process these tests start (and of their own listeners)."""


@pytest.fixture(autouse=True)
def ros_domain(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", DOMAIN_ID)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("RMW_IMPLEMENTATION", os.environ.get("RMW_IMPLEMENTATION",
                                                            "rmw_fastrtps_cpp"))


@pytest.fixture(scope="session")
def bag():
    if not (BAG / "metadata.yaml").is_file():
        pytest.skip("bags/braking_turn_chatter missing (make bags)")
    return BAG
