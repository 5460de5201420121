"""Quality gates run by the test suite (and so by CI): the type checker with the configuration
in pyproject.toml ([tool.mypy]), the linter and the formatter check ([tool.ruff]) over the
code, the tests, the benchmarks and the examples, and the documentation site built with
warnings as errors (mkdocs.yml, `strict: true`). Each runs as a subprocess; a failure shows
the tool's output."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what ``ruff check`` and ``ruff format --check`` cover
RUFF_PATHS = ["src", "tests", "benchmarks", "examples"]


def _tool(name: str) -> str:
    """The console script ``name`` of this interpreter's environment."""
    exe = Path(sys.executable).parent / name
    if not exe.exists():
        pytest.fail(
            f"{name} is not installed beside {sys.executable}: it is in the 'test' extra "
            "(pip install -e '.[test]')"
        )
    return str(exe)


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", NO_COLOR="1", MYPY_FORCE_COLOR="0")
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env)


def test_mypy_is_clean():
    """``mypy`` with no arguments: the files and options come from pyproject.toml."""
    p = _run([_tool("mypy")], timeout=900)
    out = (p.stdout + p.stderr).strip()
    assert p.returncode == 0, f"mypy (config in pyproject.toml) reports:\n{out}"
    assert "Success: no issues found" in out, out


def test_ruff_check_is_clean():
    """``ruff check`` (rules from pyproject.toml [tool.ruff.lint]) finds nothing."""
    p = _run([_tool("ruff"), "check", "--no-cache", *RUFF_PATHS], timeout=300)
    out = (p.stdout + p.stderr).strip()
    assert p.returncode == 0, f"ruff check reports:\n{out}"
    assert "All checks passed!" in out, out


def test_ruff_format_check_is_clean():
    """``ruff format --check``: every file is as the formatter writes it (fix with
    ``ruff format src tests benchmarks examples``)."""
    p = _run([_tool("ruff"), "format", "--check", "--no-cache", *RUFF_PATHS], timeout=300)
    out = (p.stdout + p.stderr).strip()
    assert p.returncode == 0, f"ruff format --check would reformat:\n{out}"
    assert "already formatted" in out and "would be reformatted" not in out, out


def test_docs_site_builds_strict(tmp_path):
    """``mkdocs build --strict`` into a temporary folder: no warning (broken links, pages
    outside the nav, docstrings mkdocstrings cannot render), and the API reference is there."""
    site = tmp_path / "site"
    p = _run([_tool("mkdocs"), "build", "--strict", "--site-dir", str(site)], timeout=900)
    out = (p.stdout + p.stderr).strip()
    assert p.returncode == 0, f"mkdocs build --strict failed:\n{out}"
    assert "WARNING" not in out, out
    tutorial = (site / "tutorial" / "index.html").read_text(encoding="utf-8")
    assert "from zero to a study, a validation, a calibration and a sweep" in tutorial
    api = (site / "api" / "solve" / "index.html").read_text(encoding="utf-8")
    assert "lspump.solve.solver.Solver" in api  # rendered from the docstrings
    assert (site / "api" / "core" / "index.html").read_text(encoding="utf-8").count(
        "read_provenance"
    ) >= 1


def test_package_metadata_license_and_typing():
    """The installed distribution: MIT license file, authors, classifiers, project URLs, the
    single-sourced version, ``py.typed`` (PEP 561) in the package."""
    from importlib import metadata, resources

    import lspump

    md = metadata.metadata("lspump")
    assert md["Version"] == lspump.__version__
    assert md["License"] == "MIT" or "MIT" in (md.get("License-Expression") or "")
    assert "the lspump developers" in (md["Author"] or md["Author-email"] or "")
    classifiers = md.get_all("Classifier") or []
    assert "Typing :: Typed" in classifiers
    assert "License :: OSI Approved :: MIT License" in classifiers
    urls = dict(u.split(", ", 1) for u in md.get_all("Project-URL") or [])
    assert urls["Homepage"] == "https://github.com/lspump/lspump"
    assert (resources.files("lspump") / "py.typed").is_file()
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "the lspump developers" in text


def test_version_option(cli):
    import lspump

    r = cli("--version")
    assert r.exit_code == 0 and r.stdout.strip() == f"lspump {lspump.__version__}"
