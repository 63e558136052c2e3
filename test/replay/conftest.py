"""The replay tests' ROS environment: a domain of their own, discovery on loopback only."""

import os
from pathlib import Path

import pytest

from bench.ros_domains import lease_domain_id

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "bags" / "braking_turn_chatter"


@pytest.fixture(autouse=True, scope="module")
def ros_domain():
    """Each module's processes (and its listeners) in a leased ROS_DOMAIN_ID of their own."""
    with lease_domain_id() as domain, pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROS_DOMAIN_ID", str(domain))
        mp.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        mp.setenv("RMW_IMPLEMENTATION", os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp"))
        yield domain


@pytest.fixture(scope="session")
def bag():
    if not (BAG / "metadata.yaml").is_file():
        pytest.skip("bags/braking_turn_chatter missing (make bags)")
    return BAG
