"""The package's shape: the layered import graph (import-linter contracts in pyproject.toml),
an explicit public API per module, the public pipeline importable from ``lspump``."""

import importlib
import pkgutil
from pathlib import Path

import pytest

import lspump

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    """Lower stages never import higher ones, and sibling modules import each other without
    cycles (pyproject.toml [tool.importlinter])."""
    from importlinter.cli import lint_imports

    assert lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True) == 0


def _modules():
    """Every public module (private ones, ``_name``, declare no API and are not cases)."""
    for m in pkgutil.walk_packages(lspump.__path__, "lspump."):
        if not any(part.startswith("_") for part in m.name.split(".")):
            yield m.name


def test_the_module_walk_finds_the_package():
    names = list(_modules())
    assert len(names) > 80 and "lspump.cli.app" in names and "lspump.solve.simulation" in names


@pytest.mark.parametrize("name", sorted(_modules()))
def test_every_module_declares_its_public_api(name):
    mod = importlib.import_module(name)
    assert hasattr(mod, "__all__"), f"{name} has no __all__"
    assert len(mod.__all__) > 0, f"{name}.__all__ is empty"  # never an empty loop below
    for n in mod.__all__:
        assert not n.startswith("_") or n == "__version__", f"{name} exports private {n}"
        assert hasattr(mod, n), f"{name}.__all__ names {n}, which does not exist"


def test_top_level_exports_the_pipeline():
    for n in lspump.__all__:
        assert getattr(lspump, n) is not None, n
    assert {
        "load",
        "simulate",
        "trim",
        "loop_transfer",
        "analyze",
        "verify",
        "sweep",
        "validate",
        "calibrate",
        "run_study",
        "Solver",
    } <= set(lspump.__all__)
    with pytest.raises(AttributeError, match="no attribute 'bogus'"):
        lspump.bogus  # noqa: B018


def test_no_dynamic_imports_that_hide_failures():
    """Commands are registered by plain imports: no __import__ whose ImportError is swallowed."""
    files = list((ROOT / "src" / "lspump").rglob("*.py"))
    assert len(files) > 80  # the walk found the package (never an empty loop)
    for p in files:
        text = p.read_text()
        assert "__import__(" not in text, p
