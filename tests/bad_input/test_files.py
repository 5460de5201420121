"""Files: interrupted writes leave nothing behind, a failed command writes nothing, figures are
written atomically, a damaged native-driver cache is rebuilt, a closed pipe is not an error."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from lspump.errors import LspumpError


def _child(tmp_path, body):
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(body))
    return subprocess.Popen(
        [sys.executable, str(script)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_interrupted_atomic_write_leaves_no_temp_file(tmp_path, sig):
    p = _child(
        tmp_path,
        """
        import signal, time
        from lspump.io import atomic_write, install_signal_cleanup
        # a test runner started in the background hands its children SIGINT ignored; the case
        # under test is an interactive Ctrl+C, so restore Python's default handler
        signal.signal(signal.SIGINT, signal.default_int_handler)
        install_signal_cleanup()
        def writer(tmp):
            with open(tmp, "w") as fh:
                fh.write("partial")
            print("writing", flush=True)
            time.sleep(60)
        atomic_write("out.csv", writer)
    """,
    )
    assert p.stdout.readline().strip() == "writing"
    p.send_signal(sig)
    p.wait(timeout=30)
    assert p.returncode != 0
    assert sorted(f.name for f in tmp_path.iterdir()) == ["child.py"]


def test_cli_killed_while_computing_writes_nothing(tmp_path):
    env = dict(os.environ)
    p = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "from lspump.cli import main; main()",
            "simulate",
            "--params",
            "thesis-scenario2",
            "--t-end",
            "60",
            "--out",
            "run.parquet",
            "--plot",
            "figs",
            "--summary",
            "figs/s.json",
        ],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    time.sleep(3.0)  # imports done, integrating
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=60)
    assert p.returncode == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []
    assert b"Traceback" not in p.stderr.read()


def test_failed_output_removes_the_others(tmp_path, cli, monkeypatch):
    """--out and --plot: if writing a figure fails, the trajectory is not left behind either
    (and the figure folder the command created is removed)."""
    from lspump.plotting import common

    def broken(fig, suffix, provenance=None):
        def write(tmp):
            raise OSError("disk full")

        return write

    monkeypatch.setattr(common, "figure_writer", broken)
    r = cli("simulate", "--t-end", "0.2", "--out", "run.csv", "--plot", "figs")
    assert r.exit_code == 2 and "disk full" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_figure_written_atomically(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from lspump.plotting.common import save_figure

    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    out = save_figure(fig, tmp_path / "a.svg")
    assert out.read_text().startswith("<?xml")

    def fail(*a, **k):
        raise RuntimeError("renderer crashed")

    monkeypatch.setattr(fig, "savefig", fail)
    with pytest.raises(LspumpError, match="could not write .*b.png: renderer crashed"):
        save_figure(fig, tmp_path / "b.png")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.svg"]


_RUN = (
    "import lspump, json; r = lspump.simulate(lspump.load('thesis'), t_end=0.2); "
    "print(json.dumps([r.solver['integrator'], r.solver['fallback'], float(r.x[-1, 0])]))"
)


@pytest.mark.parametrize("damage", ["truncate", "corrupt", "no-digest"])
def test_damaged_native_cache_is_rebuilt(tmp_path, damage):
    """A later process finds the cached driver truncated (a full disk), corrupted or without
    its digest: it rebuilds it instead of crashing with a bus error or silently falling back."""
    import json

    from lspump.solve import native

    if not native.available():
        pytest.skip("no C compiler: the native path falls back by design")
    env = dict(os.environ, LSPUMP_CACHE_DIR=str(tmp_path))

    def run():
        r = subprocess.run(
            [sys.executable, "-c", _RUN], env=env, capture_output=True, text=True, timeout=120
        )
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    first = run()
    (lib,) = tmp_path.glob("cvodes-native-motor-*.so")
    data = lib.read_bytes()
    if damage == "truncate":
        lib.write_bytes(data[: len(data) // 3])
    elif damage == "corrupt":
        lib.write_bytes(bytes(b ^ 0x5A for b in data))
    else:
        lib.with_name(lib.name + ".sha256").unlink()
    second = run()
    assert second == first and second[:2] == ["native", None]
    assert lib.read_bytes() == data  # rebuilt, not loaded damaged


def test_closed_stdout_pipe_is_not_an_error(tmp_path):
    p = subprocess.Popen(
        [sys.executable, "-c", "from lspump.cli import main; main()", "params", "show", "thesis"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
    )
    p.stdout.close()  # like '| head' exiting at once
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert p.returncode == 0 and "Traceback" not in err and "error" not in err
