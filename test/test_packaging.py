"""The ament_python packaging: package.xml, setup.py and the installed ament layout."""

import ast
import importlib
import importlib.metadata
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

PACKAGE = 'chatter_monitor'
REPO = Path(__file__).resolve().parent.parent
PACKAGE_XML = ET.parse(REPO / 'package.xml').getroot()
EXEC_DEPENDS = [element.text for element in PACKAGE_XML.findall('exec_depend')]

# What to import to check each exec_depend (rosdep key -> Python module). A new exec_depend
# must be added here, so that the test below keeps covering all of them.
IMPORT_FOR_DEPEND = {
    'rclpy': 'rclpy',
    'std_msgs': 'std_msgs.msg',
    'geometry_msgs': 'geometry_msgs.msg',
    'sensor_msgs': 'sensor_msgs.msg',
    'nav_msgs': 'nav_msgs.msg',
    'diagnostic_msgs': 'diagnostic_msgs.msg',
    'python3-numpy': 'numpy',
    'python3-scipy': 'scipy',
    'python3-yaml': 'yaml',
    'python3-matplotlib': 'matplotlib',
    'rcl_interfaces': 'rcl_interfaces.msg',
    'rosgraph_msgs': 'rosgraph_msgs.msg',
    'python3-tqdm': 'tqdm',
    'python3-rosbags-pip': 'rosbags.rosbag2',
    'python3-mcap-pip': 'mcap.reader',
    'python3-mcap-ros2-support-pip': 'mcap_ros2.reader',
}
# rosdep key -> PyPI distribution, for the python3-* keys.
PYPI_FOR_DEPEND = {
    'python3-yaml': 'pyyaml',
    'python3-rosbags-pip': 'rosbags',
    'python3-mcap-pip': 'mcap',
    'python3-mcap-ros2-support-pip': 'mcap-ros2-support',
}


def setup_py_keywords() -> dict:
    """Return the literal keyword arguments of setup.py's setup() call."""
    tree = ast.parse((REPO / 'setup.py').read_text(encoding='utf-8'))
    names = {
        target.id: node.value
        for node in tree.body
        if isinstance(node, ast.Assign)
        for target in node.targets
        if isinstance(target, ast.Name)
    }
    calls = [
        node for node in ast.walk(tree)
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup'
    ]
    assert len(calls) == 1, 'setup.py should call setup() exactly once'
    keywords = {}
    for keyword in calls[0].keywords:
        value = keyword.value
        if isinstance(value, ast.Name):
            value = names[value.id]
        try:
            keywords[keyword.arg] = ast.literal_eval(value)
        except ValueError:
            keywords[keyword.arg] = None  # computed (e.g. find_packages()); not compared here
    return keywords


def test_package_xml_is_format_3_ament_python():
    assert PACKAGE_XML.tag == 'package'
    assert PACKAGE_XML.get('format') == '3'
    assert PACKAGE_XML.findtext('export/build_type') == 'ament_python'


def test_package_xml_name_and_version_match_setup_py():
    keywords = setup_py_keywords()
    assert PACKAGE_XML.findtext('name') == keywords['name'] == PACKAGE
    assert PACKAGE_XML.findtext('version') == keywords['version']


def test_resource_marker_is_named_after_the_package():
    assert (REPO / 'resource' / PACKAGE).is_file()


@pytest.mark.parametrize('depend', EXEC_DEPENDS)
def test_exec_depend_is_importable(depend):
    assert depend in IMPORT_FOR_DEPEND, f'add an import for exec_depend {depend!r} to this test'
    importlib.import_module(IMPORT_FOR_DEPEND[depend])


def test_python_exec_depends_match_install_requires():
    from_xml = {
        PYPI_FOR_DEPEND.get(depend, depend.removeprefix('python3-'))
        for depend in EXEC_DEPENDS
        if depend.startswith('python3-')
    }
    install_requires = setup_py_keywords()['install_requires']
    from_setup = {re.split(r'[<>=!~;\[ ]', req, maxsplit=1)[0].lower() for req in install_requires}
    assert from_xml == from_setup


def test_package_prefix_resolves_to_an_ament_prefix():
    prefix = Path(get_package_prefix(PACKAGE))
    marker = prefix / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file(), f'run `make venv`: no ament marker at {marker}'


def test_share_directory_holds_package_xml_and_config():
    share = Path(get_package_share_directory(PACKAGE))
    assert (share / 'package.xml').is_file()
    assert (share / 'config').is_dir()


def test_share_config_has_every_source_config_file():
    share = Path(get_package_share_directory(PACKAGE))
    source_files = [p.relative_to(REPO) for p in (REPO / 'config').rglob('*') if p.is_file()]
    missing = [str(rel) for rel in source_files if not (share / rel).is_file()]
    assert not missing, f'not in {share} (re-run `make venv`): {missing}'


def test_every_console_script_is_installed_under_lib_package():
    prefix = Path(get_package_prefix(PACKAGE))
    entry_points = importlib.metadata.distribution(PACKAGE).entry_points
    names = [ep.name for ep in entry_points.select(group='console_scripts')]
    assert 'chatter_analyze' in names
    for name in names:
        exe = prefix / 'lib' / PACKAGE / name
        assert exe.is_file(), f'{exe} is missing'
        assert os.access(exe, os.X_OK), f'{exe} is not executable'


def test_chatter_analyze_help_exits_zero():
    exe = Path(get_package_prefix(PACKAGE)) / 'lib' / PACKAGE / 'chatter_analyze'
    result = subprocess.run(
        [str(exe), '--help'], capture_output=True, text=True, timeout=120, check=False,
    )
    assert result.returncode == 0, result.stderr
    assert 'usage' in result.stdout.lower()
