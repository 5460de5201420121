"""Progress without a terminal: a line on stderr every few seconds with what is done of the
total and the ETA, a closing line; ``--quiet`` (and ``--json``) silence it."""

import re

import pytest

from lspump.cli import common


@pytest.fixture
def every_call(monkeypatch):
    """A progress line at every callback (the interval is 5 s outside the tests)."""
    monkeypatch.setattr(common, "PLAIN_EVERY", 0.0)


def test_plain_lines_every_interval(monkeypatch, capsys):
    clock = iter([100.0, 101.0, 106.0, 107.0, 112.5, 113.0])
    monkeypatch.setattr(common.time, "monotonic", lambda: next(clock))
    p = common._Plain("sweep", amount=400, unit="designs")  # t0 = 100
    p(0.1)  # 101: within the first 5 s, nothing
    p(0.25)  # 106: a line
    p(0.3)  # 107: 1 s after the last line, nothing
    p(0.5)  # 112.5: a line
    p.close()  # 113
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "sweep: 100/400 designs done (25%), 6 s elapsed, ETA 18 s",
        "sweep: 200/400 designs done (50%), 12 s elapsed, ETA 12 s",
        "sweep: finished (400 designs) in 13 s",
    ]


def test_plain_without_known_end(monkeypatch, capsys):
    clock = iter([0.0, 6.0, 7.0])
    monkeypatch.setattr(common.time, "monotonic", lambda: next(clock))
    p = common._Plain("orbit", known_end=False)
    p(description="orbit: shooting")
    p.close()
    assert capsys.readouterr().err.splitlines() == [
        "orbit: shooting: 6 s elapsed, no known end",
        "orbit: finished in 7 s",
    ]


def test_sweep_shows_done_total_and_eta_on_stderr(cli, every_call):
    r = cli("sweep", "--params", "thesis-scenario2", "--vary", "K_AG=1:20:12")
    assert r.exit_code == 0, r.output
    lines = r.stderr.strip().splitlines()
    done = [ln for ln in lines if "designs done" in ln]
    assert done, r.stderr
    for ln in done:
        assert re.fullmatch(r"sweep: \d+/12 designs done \(\d+%\), \d+ s elapsed, ETA \d+ s", ln)
    assert re.fullmatch(r"sweep: finished \(12 designs\) in \d+ s", lines[-1])
    assert "K_AG" in r.stdout  # the table still goes to stdout


def test_simulate_counts_simulated_seconds(cli, every_call):
    r = cli("simulate", "--t-end", "0.4")
    assert r.exit_code == 0, r.output
    assert re.search(r"simulating thesis: [\d.]+/0\.4 s done \(\d+%\)", r.stderr), r.stderr


@pytest.mark.parametrize("flag", ["--quiet", "-q", "--json"])
def test_quiet_and_json_silence_progress(cli, every_call, flag):
    r = cli("sweep", "--params", "thesis-scenario2", "--vary", "K_AG=1:20:12", flag)
    assert r.exit_code == 0, r.output
    assert r.stderr == ""
