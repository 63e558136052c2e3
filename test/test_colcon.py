"""colcon builds the package into the layout a ROS workspace gets (and `ros2 run` expects).

The package's files are copied to a temporary workspace (the source tree holds `.venv`,
whose `share/` has other packages' package.xml files colcon would crawl), built there with
colcon's own build, install and log folders, and the install space is checked: the console
scripts under `install/chatter_monitor/lib/chatter_monitor/`, the ament index marker, and
`share/chatter_monitor` with package.xml and the parameter files. Nothing is written to the
repository.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
COLCON = Path(sys.prefix) / 'bin' / 'colcon'
PACKAGE = 'chatter_monitor'
EXECUTABLES = ('chatter_analyze', 'chatter_monitor_node')
_SKIP = shutil.ignore_patterns('__pycache__', '*.pyc', '*.egg-info')


def copy_package(dest: Path) -> None:
    """The files setup.py builds from: top-level files, resource/, config/, Python packages."""
    dest.mkdir(parents=True)
    for path in REPO.iterdir():
        if path.name.startswith('.'):
            continue
        if path.is_file():
            shutil.copy2(path, dest / path.name)
        elif path.name in ('resource', 'config') or (
                path.is_dir() and (path / '__init__.py').is_file() and path.name != 'test'):
            shutil.copytree(path, dest / path.name, ignore=_SKIP)


@pytest.fixture(scope='module')
def install(tmp_path_factory):
    if not COLCON.is_file():
        pytest.skip(f'no colcon at {COLCON} (run `make venv`)')
    ws = tmp_path_factory.mktemp('colcon_ws')
    copy_package(ws / 'src' / PACKAGE)
    env = dict(os.environ, COLCON_HOME=str(ws / 'colcon_home'))
    result = subprocess.run(
        [str(COLCON), '--log-base', str(ws / 'log'), 'build',
         '--base-paths', str(ws / 'src'), '--build-base', str(ws / 'build'),
         '--install-base', str(ws / 'install'), '--event-handlers', 'console_direct+'],
        cwd=ws, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    return ws / 'install'


def test_colcon_installs_the_executables_where_ros2_run_looks(install):
    lib = install / PACKAGE / 'lib' / PACKAGE
    for name in EXECUTABLES:
        exe = lib / name
        assert exe.is_file(), f'{exe} missing; have {sorted(p.name for p in lib.iterdir())}'
        assert os.access(exe, os.X_OK)


def test_colcon_installs_the_ament_index_marker_and_share(install):
    prefix = install / PACKAGE
    assert (prefix / 'share/ament_index/resource_index/packages' / PACKAGE).is_file()
    share = prefix / 'share' / PACKAGE
    assert (share / 'package.xml').is_file()
    for name in ('chatter_monitor.yaml', 'reference_motorcycle.yaml'):
        assert (share / 'config' / name).is_file()


def test_the_installed_node_runs_from_the_install_space(install):
    prefix = install / PACKAGE
    [site] = prefix.glob('lib/python3*/site-packages')
    paths = [str(site), *filter(None, os.environ.get('PYTHONPATH', '').split(os.pathsep))]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths), AMENT_PREFIX_PATH=str(prefix))
    result = subprocess.run([str(prefix / 'lib' / PACKAGE / 'chatter_monitor_node'), '--help'],
                            env=env, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert 'motorcycle_params' in result.stdout


def test_colcon_installs_the_product_packages_only(install):
    [site] = (install / PACKAGE).glob('lib/python3*/site-packages')
    packages = {p.name for p in site.iterdir() if (p / '__init__.py').is_file()}
    assert packages == {'chatter_monitor', 'msg_adapters'}
