"""Write every validation figure and print the numbers docs/validation.md quotes.

``python -m validation [OUT_DIR]`` (``make figures``).
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
from pathlib import Path

import validation as package

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "figures"
#: The modules whose ``main`` prints a table of docs/validation.md, in its order.
TABLES = ("numbers", "attribution", "crossing_robustness", "swingarm_sign")
#: Figure modules beyond the ``fig*`` ones.
FIGURES = ("estimator_response",)  # docs/operating_point.md


def main(argv: list[str] | None = None) -> int:
    """Make each ``fig*`` module's figure in OUT_DIR (default: docs/figures)."""
    args = sys.argv[1:] if argv is None else argv
    out_dir = Path(args[0]) if args else DEFAULT_OUT
    out_dir.mkdir(parents=True, exist_ok=True)
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith("fig"):
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            print(f"{info.name}: {module.make(out_dir)}")
    for name in FIGURES:
        module = importlib.import_module(f"{package.__name__}.{name}")
        print(f"{name}: {module.make(out_dir)}")
    for name in TABLES:
        if importlib.util.find_spec(f"{package.__name__}.{name}") is not None:
            print()
            importlib.import_module(f"{package.__name__}.{name}").main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
