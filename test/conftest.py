"""Shared pytest set-up: the ROS environment that `make test` exports, for plain `pytest` too."""

import os
import sys

# The venv is the ament prefix (see tools/install_ament_layout.py). Append rather than prepend
# so that an explicitly set AMENT_PREFIX_PATH (e.g. the Makefile's) keeps precedence.
_prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
if sys.prefix not in _prefixes:
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join([*_prefixes, sys.prefix])

# Keep DDS discovery on loopback: nothing a test starts talks on the machine's network.
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
