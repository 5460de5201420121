"""The engines and the store: the same bits on every engine, on a local Dask cluster and on a
scheduler and worker started as subprocesses; resume after an interruption, a dying worker
and a killed process; another spec refused; one writer at a time."""

import logging
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from lspump.campaign import CampaignStore, parse_spec, run_campaign
from lspump.errors import LspumpError

SPEC = """[campaign]
name = "engine test"
params = "thesis"
sampler = "lhs"
n = 40
seed = 9
levels = ["eig", "df"]
chunk_size = 5
[vary]
K_AG = { low = 1, high = 30, scale = "log" }
area_factor_control = { low = 0.3, high = 1.0 }
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The campaign computed in this process (serial engine)."""
    d = tmp_path_factory.mktemp("ref") / "store"
    run = run_campaign(parse_spec(SPEC), d, engine="serial")
    assert run.n_computed == 40 and run.complete
    return pd.read_parquet(d / "results")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serial_store_layout_and_contract(reference, tmp_path):
    df = reference
    assert len(df) == 40 and df["design"].tolist() == list(range(40))
    for c in (
        "design_hash",
        "K_AG",
        "area_factor_control",
        "branch",
        "stable",
        "max_real",
        "df_actuator_limit_cycle",
        "df_spool_limit_cycle",
        "lspump_version",
        "params_hash",
        "spec_hash",
    ):
        assert c in df.columns, c
    assert df["stable"].dtype == bool and df["df_spool_limit_cycle"].dtype == bool
    assert df["df_actuator_limit_cycle"].dtype == bool


def test_processes_and_local_dask_give_the_same_bits(reference, tmp_path, bit_identical):
    for engine in ("processes", "dask"):
        d = tmp_path / engine
        run = run_campaign(parse_spec(SPEC), d, engine=engine, workers=2)
        assert run.workers == 2 and run.n_computed == 40
        bit_identical(pd.read_parquet(d / "results"), reference)


@pytest.mark.slow
def test_scheduler_and_worker_subprocesses_give_the_same_bits(reference, tmp_path, bit_identical):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
        )
        time.sleep(1.0)
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "worker",
                    addr,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "2",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
        )
        run = run_campaign(parse_spec(SPEC), tmp_path / "s", scheduler=addr)
        assert run.workers >= 1 and run.n_computed == 40
        bit_identical(pd.read_parquet(tmp_path / "s" / "results"), reference)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    with pytest.raises(LspumpError, match="cannot reach a Dask scheduler"):
        run_campaign(parse_spec(SPEC), tmp_path / "s", scheduler=f"tcp://127.0.0.1:{_free_port()}")
    with pytest.raises(LspumpError, match="not both"):
        run_campaign(parse_spec(SPEC), tmp_path / "s", scheduler="tcp://127.0.0.1:1", workers=2)
    assert not (tmp_path / "s").exists()


def test_interrupted_run_resumes_without_recomputing(reference, tmp_path, bit_identical):
    d = tmp_path / "s"
    calls = []

    def stop_after_two_chunks(done, total):
        calls.append(done)
        if done >= 10:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(parse_spec(SPEC), d, engine="serial", progress=stop_after_two_chunks)
    st = CampaignStore.open(d)
    assert st.done_chunks() == {0, 1} and not st.complete
    status = st.status()
    assert status["levels"]["eig"] == {"done": 10, "total": 40}
    assert status["runs"][-1]["status"].startswith("interrupted")
    run = run_campaign(parse_spec(SPEC), d, engine="serial")
    assert (run.n_reused, run.n_computed, run.complete) == (10, 30, True)
    again = run_campaign(parse_spec(SPEC), d, engine="serial")
    assert (again.n_reused, again.n_computed) == (40, 0)
    bit_identical(pd.read_parquet(d / "results"), reference)


def test_another_spec_on_the_store_is_refused(reference, tmp_path):
    d = tmp_path / "s"
    run_campaign(parse_spec(SPEC), d, engine="serial")
    before = sorted(p.name for p in (d / "results").iterdir())
    for change in (("n = 40", "n = 41"), ("seed = 9", "seed = 10"), ('"eig", "df"', '"eig"')):
        with pytest.raises(LspumpError, match="holds another campaign") as e:
            run_campaign(parse_spec(SPEC.replace(*change)), d, engine="serial")
        assert "use a new --store" in str(e.value)
    assert sorted(p.name for p in (d / "results").iterdir()) == before
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x.txt").write_text("mine")
    with pytest.raises(LspumpError, match="not empty and not a campaign store"):
        run_campaign(parse_spec(SPEC), tmp_path / "other", engine="serial")


def test_one_writer_at_a_time(tmp_path):
    d = tmp_path / "s"
    st = CampaignStore.create_or_open(d, parse_spec(SPEC))
    with st.lock():
        with pytest.raises(LspumpError, match="being written by another run"):
            run_campaign(parse_spec(SPEC), d, engine="serial")


@pytest.mark.slow
def test_a_dying_worker_loses_nothing(reference, tmp_path, bit_identical):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster:
        pids = [n.process.pid for n in cluster.workers.values()]  # the nannies' workers
        killed = []

        def kill_one(done, total):
            if done > 0 and not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        run = run_campaign(
            parse_spec(SPEC),
            tmp_path / "s",
            scheduler=cluster.scheduler_address,
            progress=kill_one,
            window=4,
        )
    assert killed and run.complete and run.n_computed == 40
    bit_identical(pd.read_parquet(tmp_path / "s" / "results"), reference)


_SLOW_SPEC = SPEC.replace("n = 40", "n = 400").replace("chunk_size = 5", "chunk_size = 8")


def _cli(*args):
    # a test runner started in the background (``cmd &`` in a shell without job control)
    # hands its children SIGINT ignored, and Python then keeps it ignored: the CLI child gets
    # Python's own Ctrl-C handler back, as in a terminal
    boot = (
        "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from lspump.cli import main; main()"
    )
    return [sys.executable, "-c", boot, *args]


@pytest.mark.slow
@pytest.mark.parametrize(
    "sig, engine", [(signal.SIGKILL, "dask"), (signal.SIGTERM, "serial"), (signal.SIGINT, "serial")]
)
def test_killed_process_resumes(tmp_path, sig, engine, bit_identical):
    spec = tmp_path / "spec.toml"
    spec.write_text(_SLOW_SPEC)
    d = tmp_path / "s"
    p = subprocess.Popen(
        _cli(
            "campaign",
            "run",
            str(spec),
            "--store",
            str(d),
            "--engine",
            engine,
            "--workers",
            "1",
            "--quiet",
        ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if (d / "results").is_dir() and len(list((d / "results").glob("chunk-*"))) >= 2:
                break
            if p.poll() is not None:
                break
            time.sleep(0.05)
        assert p.poll() is None, "finished before it could be killed: make the spec slower"
        os.kill(p.pid, sig)
        p.wait(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    if sig == signal.SIGTERM:
        assert p.returncode == 128 + signal.SIGTERM, p.stderr.read().decode()[-2000:]
    elif sig == signal.SIGINT:
        assert p.returncode == 130, p.stderr.read().decode()[-2000:]
    st = CampaignStore.open(d)
    n_done = st.designs_done()
    assert 0 < n_done < 400
    if sig == signal.SIGKILL:  # the local cluster's worker processes went with it
        time.sleep(2.0)
        out = subprocess.run(
            ["ps", "-o", "pid=", "--ppid", str(p.pid)], capture_output=True, text=True
        ).stdout.split()
        assert out == []
    run = run_campaign(parse_spec(_SLOW_SPEC), d, engine="serial")
    assert run.n_reused == n_done and run.n_computed == 400 - n_done and run.complete
    assert not list((d / "results").glob(".chunk-*"))  # no temporary file left
    ref = tmp_path / "ref"
    run_campaign(parse_spec(_SLOW_SPEC), ref, engine="serial")
    bit_identical(pd.read_parquet(d / "results"), pd.read_parquet(ref / "results"))


@pytest.mark.slow
def test_a_dying_pool_worker_loses_nothing(reference, tmp_path, bit_identical):
    """The plain process pool: a worker killed mid-run breaks the pool; it is restarted and
    the chunks in flight run again."""
    import psutil

    me = psutil.Process()
    before = {c.pid for c in me.children(recursive=True)}
    killed = []

    def kill_one(done, total):
        if done > 0 and not killed:
            new = [c for c in me.children(recursive=True) if c.pid not in before]
            workers = [c for c in new if "spawn_main" in " ".join(c.cmdline())]
            if workers:
                os.kill(workers[0].pid, signal.SIGKILL)
                killed.append(workers[0].pid)

    run = run_campaign(
        parse_spec(SPEC), tmp_path / "s", engine="processes", workers=2, progress=kill_one
    )
    assert killed and run.complete and run.n_computed == 40
    bit_identical(pd.read_parquet(tmp_path / "s" / "results"), reference)
