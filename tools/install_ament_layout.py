"""Give an editable (``pip install -e .``) install the ament layout that ``ros2 run`` expects.

``colcon build`` installs a package's ``data_files`` and puts its console scripts in
``<prefix>/lib/<pkg>/`` (see ``setup.cfg``). An editable pip install does neither reliably:
data files may or may not land in the prefix, and console scripts go to ``<venv>/bin``. This
script fills the gap inside a virtual environment, so that with ``AMENT_PREFIX_PATH`` set to
the venv ``ament_index_python.packages.get_package_prefix('chatter_monitor')`` resolves and
``<prefix>/lib/chatter_monitor/<exe>`` runs, the way ``ros2 run chatter_monitor <exe>`` would.

It writes, as symlinks into the source tree (so edits are live):

- ``share/ament_index/resource_index/packages/chatter_monitor`` (the package marker),
- ``share/chatter_monitor/package.xml``,
- ``share/chatter_monitor/config/...`` (every file under ``config/``),

and ``lib/chatter_monitor/<exe>`` symlinks to ``<venv>/bin/<exe>`` for every console script
that the installed distribution declares. Symlinks it made earlier that are no longer wanted
are removed; regular files are only ever replaced where a link is wanted.

Run it with the venv's interpreter after ``pip install -e .``::

    .venv/bin/python tools/install_ament_layout.py
"""

from __future__ import annotations

import argparse
import importlib.metadata
import sys
import sysconfig
from pathlib import Path

PACKAGE = 'chatter_monitor'
SOURCE_DIR = Path(__file__).resolve().parent.parent


class LayoutError(Exception):
    """The source tree or the installed distribution is not what the layout needs."""


def wanted_links(source_dir: Path, prefix: Path, scripts_dir: Path) -> dict[Path, Path]:
    """Map each link to create under ``prefix`` to the file it should point at.

    Parameters
    ----------
    source_dir
        The package's source tree (holds ``package.xml``, ``resource/`` and ``config/``).
    prefix
        The install prefix (the venv root).
    scripts_dir
        Where pip put the console scripts (``<venv>/bin``).

    Returns
    -------
    dict[Path, Path]
        ``{link path: target path}``, all absolute.

    Raises
    ------
    LayoutError
        If a source file or a console script is missing, or the distribution is not installed.
    """
    share = prefix / 'share' / PACKAGE
    links: dict[Path, Path] = {
        prefix / 'share/ament_index/resource_index/packages' / PACKAGE:
            source_dir / 'resource' / PACKAGE,
        share / 'package.xml': source_dir / 'package.xml',
    }
    config_dir = source_dir / 'config'
    if config_dir.is_dir():
        for path in sorted(config_dir.rglob('*')):
            if path.is_file():
                links[share / path.relative_to(source_dir)] = path

    try:
        dist = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError as err:
        msg = f'{PACKAGE} is not installed in {sys.prefix}; run `pip install -e .` first'
        raise LayoutError(msg) from err
    for entry_point in dist.entry_points.select(group='console_scripts'):
        links[prefix / 'lib' / PACKAGE / entry_point.name] = scripts_dir / entry_point.name

    missing = sorted(str(target) for target in links.values() if not target.is_file())
    if missing:
        msg = 'missing file(s) for the ament layout: ' + ', '.join(missing)
        raise LayoutError(msg)
    return links


def managed_dirs(prefix: Path) -> list[Path]:
    """Return the folders whose stale symlinks this script may remove."""
    return [prefix / 'share' / PACKAGE, prefix / 'lib' / PACKAGE]


def install(links: dict[Path, Path], prefix: Path) -> list[str]:
    """Create the symlinks and remove stale ones; return one line per change."""
    changes: list[str] = []
    for directory in managed_dirs(prefix):
        if not directory.is_dir():
            continue
        for path in sorted(directory.rglob('*')):
            if path.is_symlink() and path not in links:
                path.unlink()
                changes.append(f'removed stale {path}')
    for link, target in sorted(links.items()):
        if link.is_symlink() and link.readlink() == target:
            continue
        link.parent.mkdir(parents=True, exist_ok=True)
        if link.is_symlink() or link.is_file():
            link.unlink()
        link.symlink_to(target)
        changes.append(f'{link} -> {target}')
    return changes


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        '--prefix', type=Path, default=Path(sys.prefix),
        help='install prefix (default: this interpreter\'s sys.prefix, i.e. the venv)',
    )
    parser.add_argument(
        '--scripts-dir', type=Path, default=Path(sysconfig.get_path('scripts')),
        help='where the console scripts are (default: this interpreter\'s scripts dir)',
    )
    args = parser.parse_args(argv)
    prefix = args.prefix.resolve()
    try:
        links = wanted_links(SOURCE_DIR, prefix, args.scripts_dir.resolve())
    except LayoutError as err:
        print(f'install_ament_layout: error: {err}', file=sys.stderr)
        return 1
    for line in install(links, prefix):
        print(f'install_ament_layout: {line}')
    print(f'install_ament_layout: {PACKAGE} laid out in {prefix} ({len(links)} links)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
