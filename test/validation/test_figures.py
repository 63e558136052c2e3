"""Every figure docs/ shows is made by a command in the repo (`make figures`)."""

import importlib
import pkgutil

import pytest

import validation

FIGURES = sorted(m.name for m in pkgutil.iter_modules(validation.__path__)
                 if m.name.startswith("fig"))


def test_the_docs_figures_are_all_made_here():
    assert FIGURES == ["fig11_critical_speed", "fig5_region_modes", "fig7_sensitivities",
                       "fig8_stability_regions"]


@pytest.mark.parametrize("name", FIGURES)
def test_figure_command_writes_a_png(tmp_path, name):
    path = importlib.import_module(f"validation.{name}").make(tmp_path)
    assert path.parent == tmp_path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 20_000
