"""Build script for the chatter_monitor ament_python package (colcon and pip)."""

from pathlib import Path

from setuptools import find_packages, setup

package_name = 'chatter_monitor'


def _config_data_files() -> list[tuple[str, list[str]]]:
    """Install every file under ``config/`` into ``share/<pkg>/config``, keeping sub-folders."""
    by_dir: dict[str, list[str]] = {}
    for path in sorted(p for p in Path('config').rglob('*') if p.is_file()):
        by_dir.setdefault(f'share/{package_name}/{path.parent.as_posix()}', []).append(str(path))
    return sorted(by_dir.items())


setup(
    name=package_name,
    version='0.1.0',
    # The product only: bench/, validation/ and test/ are run from the repository.
    packages=find_packages(include=['chatter_monitor', 'chatter_monitor.*', 'msg_adapters']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *_config_data_files(),
    ],
    install_requires=['numpy', 'scipy', 'pyyaml', 'matplotlib', 'tqdm', 'rosbags', 'mcap',
                      'mcap-ros2-support'],
    python_requires='>=3.10',
    zip_safe=True,
    maintainer='chatter_monitor team',
    maintainer_email='team@chatter-monitor.invalid',
    description='Online chatter-risk monitor for racing motorcycles (3-DOF rear driveline model).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'chatter_analyze = chatter_monitor.cli.analyze:main',
            'chatter_replay = chatter_monitor.cli.replay:main',
            'chatter_simulate = chatter_monitor.cli.simulate:main',
            'chatter_monitor_node = chatter_monitor.ros.node:main',
        ],
    },
)
