"""Fixtures of the session tests: a short manoeuvre, and one bag written from it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pytest
from sessions_support import SHORT, simulate_to, write_manoeuvre

if TYPE_CHECKING:
    from pathlib import Path


@pytest.fixture(scope="session")
def short_manoeuvre(tmp_path_factory) -> Path:
    return write_manoeuvre(tmp_path_factory.mktemp("manoeuvre"), SHORT)


@pytest.fixture(scope="session")
def short_bag(tmp_path_factory, short_manoeuvre) -> Path:
    """A bag chatter_simulate wrote from the short manoeuvre (seed 7), folder ``short``."""
    out = tmp_path_factory.mktemp("first") / "short"
    simulate_to(short_manoeuvre, out)
    return out
