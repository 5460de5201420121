import os
import tempfile

import matplotlib
import pytest

matplotlib.use("Agg")

# compiled integrators go to a private cache for the test session, not the user's ~/.cache
os.environ.setdefault("LSPUMP_CACHE_DIR", tempfile.mkdtemp(prefix="lspump-test-cache-"))


@pytest.fixture(scope="session")
def op1():
    """The operating point of the default set ``thesis`` (App. B's point)."""
    from lspump.model.sets import load
    from lspump.solve.operating_point import trim

    return trim(load("thesis"))


@pytest.fixture
def cli(tmp_path, monkeypatch):
    """Run the ``lspump`` CLI in an empty working folder; returns ``run(*args)``."""
    from typer.testing import CliRunner

    from lspump.cli import app

    monkeypatch.chdir(tmp_path)
    runner = CliRunner()

    def run(*args):
        return runner.invoke(app, [str(a) for a in args])

    return run


def assert_cli_error(result, needle, folder=None, before=None):
    """Exit status 2, exactly one stderr line ``error: ...`` containing ``needle``, no
    traceback, and (given ``folder`` and its listing ``before``) no new file left behind."""
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    lines = [ln for ln in result.stderr.strip().splitlines() if not ln.startswith("warning:")]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: "), lines[0]
    assert needle in lines[0], (needle, lines[0])
    assert "Traceback" not in result.output
    if folder is not None:
        after = sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))
        assert after == sorted(str(b) for b in (before or [])), after


@pytest.fixture
def cli_error():
    """The :func:`assert_cli_error` check."""
    return assert_cli_error
