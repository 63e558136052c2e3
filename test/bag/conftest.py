"""Fixtures of the bag tools' tests: small synthetic sessions, and the bundled bags' reports."""

from pathlib import Path

import pytest
from faults_support import FAULTS
from synthetic_bag import write_session

from chatter_monitor.bag import AnalysisSettings, analyse_bags

REPO = Path(__file__).resolve().parents[2]
BAGS = REPO / "bags"
BUNDLED = ("braking_turn_chatter", "braking_turn_stable", "straight_braking")


@pytest.fixture(scope="session")
def chatter_bag(tmp_path_factory):
    """4 s of the reference region ridden fast, a 19 Hz oscillation painted from 2.5 s."""
    path = tmp_path_factory.mktemp("syn") / "painted_chatter"
    return write_session(path, duration=4.0, chatter_at=2.5, growth=6.0, ride=3.0)


@pytest.fixture(scope="session")
def quiet_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("syn") / "quiet"
    return write_session(path, duration=3.0, chatter_at=None, ride=2.0, seed=2)


@pytest.fixture(scope="session")
def settings():
    return AnalysisSettings.load()


@pytest.fixture(scope="session")
def bundled_reports(tmp_path_factory):
    """The three bundled bags analysed once, in parallel: name -> report folder."""
    missing = [n for n in BUNDLED if not (BAGS / n / "metadata.yaml").is_file()]
    if missing:
        pytest.skip(f"bundled bags missing: {missing} (make bags)")
    out = tmp_path_factory.mktemp("bundled")
    bags = [BAGS / n for n in BUNDLED]
    dirs = [out / n for n in BUNDLED]
    outcomes = analyse_bags(bags, dirs, AnalysisSettings.load(), jobs=2, show_progress=False)
    for o in outcomes:
        assert o.exit_code == 0, o.error
    return dict(zip(BUNDLED, dirs, strict=True))


@pytest.fixture(scope="session")
def faulty_bags(tmp_path_factory):
    """fault -> damaged copy of bags/braking_turn_chatter, made by tools/make_faulty_bags.py."""
    import subprocess
    import sys

    source = BAGS / "braking_turn_chatter"
    if not (source / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    out = tmp_path_factory.mktemp("faulty")
    subprocess.run([sys.executable, str(REPO / "tools" / "make_faulty_bags.py"), str(source),
                    str(out)], check=True, capture_output=True, text=True, timeout=300)
    return {name: out / name for name in FAULTS}


@pytest.fixture(scope="session")
def long_bag(tmp_path_factory):
    """bags/braking_turn_chatter tiled ten times: 115 s, long enough to interrupt."""
    from faults_support import tile

    source = BAGS / "braking_turn_chatter"
    if not (source / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    return tile(source, tmp_path_factory.mktemp("long") / "long_session", 10)
