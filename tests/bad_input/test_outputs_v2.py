"""Output paths that exist but cannot be written, for every output option of every command
(issue 16 item 5): checked before any work starts, exit status 2, one line naming the option
and the path, nothing written. And temporary files a killed writer leaves: removed by the next
write of the same target.

"Cannot be written" is tested in ways that hold for root too (the test runner may be root,
for whom permission bits do not count and ``os.access`` says yes):

* ``proc``: a folder of the /proc pseudo file system (exists, takes no new files);
* ``immutable``: a folder with the immutable attribute (``chattr +i``; skipped where the file
  system or the container does not allow it);
* ``file-parent``: a regular file where the folder should be;
* ``chmod-555``: a folder without write permission (only when not root).
"""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CYCLE = str(ROOT / "examples" / "cycles" / "duty_step_ramp.toml")
SPEC = str(ROOT / "examples" / "tolerance_scenario2.toml")

# (command arguments with {F} for an output file stem / {D} for an output folder, option)
OUTPUTS = [
    (("simulate", "--t-end", "0.1", "--out", "{F}.csv"), "--out"),
    (("simulate", "--t-end", "0.1", "--summary", "{F}.json"), "--summary"),
    (("simulate", "--t-end", "0.1", "--plot", "{D}"), "--plot"),
    (("study", "scenario1", "--t-end", "0.1", "--report", "{F}.html"), "--report"),
    (("sweep", "--vary", "K_AG=1:5:2", "--out", "{F}.csv"), "--out"),
    (("sweep", "--vary", "K_AG=1:5:2", "--plot", "{F}.png"), "--plot"),
    (("sensitivity", "--plot", "{F}.png"), "--plot"),
    (("export-fmu", "--out", "{F}.fmu"), "--out"),
    (("orbit", "--out", "{F}.csv"), "--out"),
    (("orbit", "--plot", "{D}"), "--plot"),
    (("continuation", "--vary", "K_AG=1:2", "--plot", "{F}.png"), "--plot"),
    (("continuation", "--vary", "K_AG=1:2", "--out", "{F}.parquet"), "--out"),
    (("scoreboard", "--random", "0", "--out", "{F}.csv"), "--out"),
    (("scoreboard", "--random", "0", "--plot", "{F}.png"), "--plot"),
    (("efficiency", "--cycle", CYCLE, "--out", "{F}.csv"), "--out"),
    (("efficiency", "--cycle", CYCLE, "--plot", "{D}"), "--plot"),
    (("efficiency", "--cycle", CYCLE, "--summary", "{F}.json"), "--summary"),
    (("reduce", "--order", "2", "--plot", "{F}.png"), "--plot"),
    (("routh", "--symbols", "K_AG", "--plot", "{F}.png"), "--plot"),
    (("phase-plane", "--plot", "{F}.png"), "--plot"),
    (("rlocus", "--vary", "K_AG=1:2:3", "--plot", "{F}.png"), "--plot"),
    (("campaign", "run", SPEC, "--engine", "serial", "--store", "{D}"), "--store"),
]
_IDS = [f"{a[0]} {o}" for a, o in OUTPUTS]


def _immutable(folder: Path) -> None:
    if shutil.which("chattr") is None:
        pytest.skip("no chattr here")
    r = subprocess.run(["chattr", "+i", str(folder)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"chattr +i not allowed here: {r.stderr.decode().strip()}")


@pytest.fixture(params=["proc", "immutable", "file-parent", "chmod-555"])
def unwritable(request, tmp_path):
    """``(file stem, folder, the folder named in the message, listing of tmp_path)``."""
    kind = request.param
    if kind == "proc":
        if not Path("/proc/self").is_dir():
            pytest.skip("no /proc")
        yield "/proc/lspump-out", "/proc/lspump-figs", "/proc", []
        return
    if kind == "file-parent":
        (tmp_path / "blocker").write_text("a file, not a folder")
        yield "blocker/out", "blocker/figs", "blocker", ["blocker"]
        return
    d = tmp_path / "locked"
    d.mkdir()
    if kind == "chmod-555":
        if os.geteuid() == 0:
            pytest.skip("root writes into a 555 folder: it is writable for root")
        d.chmod(0o555)
        yield "locked/out", "locked/figs", "locked", ["locked"]
        d.chmod(0o755)
        return
    _immutable(d)
    try:
        yield "locked/out", "locked/figs", "locked", ["locked"]
    finally:
        subprocess.run(["chattr", "-i", str(d)], check=False)


@pytest.mark.parametrize("args,option", OUTPUTS, ids=_IDS)
def test_unwritable_output_refused_before_work(tmp_path, cli, cli_error, unwritable, args, option):
    stem, folder, named, listing = unwritable
    argv = [a.format(F=stem, D=folder) for a in args]
    path = next(a for a in argv if a.startswith((stem, folder)))
    r = cli(*argv)
    cli_error(r, f"{option} {path}", tmp_path, listing)
    line = r.stderr.strip().splitlines()[-1]
    assert named in line and ("not writable" in line or "is not a folder" in line), line


@pytest.mark.parametrize(
    "args,option",
    [o for o in OUTPUTS if "{D}" in o[0]],
    ids=[i for i, o in zip(_IDS, OUTPUTS) if "{D}" in o[0]],
)
def test_existing_unwritable_output_folder(tmp_path, cli, cli_error, args, option):
    """The output folder itself exists and cannot be written (--plot DIR, --store DIR)."""
    d = tmp_path / "figs"
    d.mkdir()
    _immutable(d)
    try:
        argv = [a.format(D="figs") for a in args]
        cli_error(cli(*argv), f"{option} figs: folder figs is not writable", tmp_path, ["figs"])
    finally:
        subprocess.run(["chattr", "-i", str(d)], check=False)


def test_campaign_report_html_unwritable(tmp_path, cli, cli_error):
    cli_error(
        cli("campaign", "report", "st", "--html", "/proc/r.html"),
        "--html /proc/r.html: folder /proc is not writable",
        tmp_path,
        [],
    )


@pytest.mark.parametrize(
    "args",
    [
        ("validate", "{data}", "--report", "/proc/r.html"),
        ("calibrate", "{data}", "--fit", "beta", "--out", "/proc/c.toml"),
    ],
    ids=["validate --report", "calibrate --out"],
)
def test_testbed_outputs_unwritable(tmp_path, cli, cli_error, args):
    data = ROOT / "src" / "lspump" / "testbed" / "data" / "synthetic_dynamic_500rpm_20lpm.csv"
    argv = [a.format(data=data) for a in args]
    cli_error(cli(*argv), f"{argv[-2]} {argv[-1]}: folder /proc is not writable", tmp_path, [])


# ------------------------------------------------------------------ library: the probe itself
def test_probe_leaves_nothing(tmp_path):
    from lspump.io import check_output_dir, check_output_path

    check_output_path(tmp_path / "a.csv", (".csv",), "--out")
    check_output_dir(tmp_path / "figs", "--plot")
    check_output_dir(tmp_path, "--plot")
    assert list(tmp_path.iterdir()) == []


def test_folder_turning_unwritable_after_the_check(tmp_path):
    """Checked, then made unwritable before the commit: still one clear error, nothing left."""
    from lspump.errors import LspumpError
    from lspump.io import Outputs, text_writer

    d = tmp_path / "out"
    d.mkdir()
    out = Outputs()
    out.add(d / "a.json", text_writer("{}"))
    out.add(d / "sub" / "b.json", text_writer("{}"))
    _immutable(d)
    try:
        with pytest.raises(LspumpError, match="(not writable|could not create the folder)"):
            out.commit()
        assert list(d.iterdir()) == []
    finally:
        subprocess.run(["chattr", "-i", str(d)], check=False)


# ------------------------------------------------------------------ temporary files
def test_stale_temp_file_of_a_dead_process_removed_by_the_next_write(tmp_path):
    from lspump.io import atomic_write, text_writer

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()  # a process id that no longer runs
    stale = tmp_path / f".run.csv.lspump-{p.pid}-abc123.tmp"
    stale.write_bytes(b"")
    other = tmp_path / f".other.csv.lspump-{p.pid}-abc123.tmp"  # another target: kept
    other.write_bytes(b"")
    live = tmp_path / f".run.csv.lspump-{os.getppid()}-xyz789.tmp"  # a running writer: kept
    live.write_bytes(b"")
    atomic_write(tmp_path / "run.csv", text_writer("t\n"))
    names = sorted(f.name for f in tmp_path.iterdir())
    assert names == sorted(["run.csv", other.name, live.name])


def test_temp_file_of_another_host_kept_until_stale(tmp_path):
    """On a shared folder a process id of another machine says nothing: its temporary file
    is removed only once older than STALE_SECONDS."""
    from lspump.io import STALE_SECONDS, atomic_write, text_writer

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    young = tmp_path / f".run.csv.lspump-{p.pid}@otherhost-abc123.tmp"
    young.write_bytes(b"")
    old = tmp_path / f".run.csv.lspump-{p.pid}@otherhost-def456.tmp"
    old.write_bytes(b"")
    t = time.time() - STALE_SECONDS - 60
    os.utime(old, (t, t))
    atomic_write(tmp_path / "run.csv", text_writer("t\n"))
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(["run.csv", young.name])


def test_old_temp_file_without_pid_removed(tmp_path):
    """The name form of earlier versions (no process id): removed once older than an hour."""
    from lspump.io import atomic_write, text_writer

    old = tmp_path / ".run.csv.k2j4h5g6.tmp"
    old.write_bytes(b"")
    young = tmp_path / ".run.csv.a1b2c3d4.tmp"
    young.write_bytes(b"")
    t = time.time() - 7200
    os.utime(old, (t, t))
    atomic_write(tmp_path / "run.csv", text_writer("t\n"))
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(["run.csv", young.name])


def test_killed_writer_temp_removed_by_the_next_run(tmp_path):
    """A writer killed outright (SIGKILL: no handler runs) leaves its temporary file; the next
    write of the same target removes it."""
    script = tmp_path / "child.py"
    script.write_text(
        textwrap.dedent("""
        import time
        from lspump.io import atomic_write
        def writer(tmp):
            open(tmp, "w").close()
            print("writing", flush=True)
            time.sleep(60)
        atomic_write("out.csv", writer)
    """)
    )
    p = subprocess.Popen(
        [sys.executable, str(script)], cwd=tmp_path, stdout=subprocess.PIPE, text=True
    )
    try:
        assert p.stdout.readline().strip() == "writing"
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    left = [f.name for f in tmp_path.iterdir() if f.name.endswith(".tmp")]
    assert left and left[0].startswith(f".out.csv.lspump-{p.pid}@")
    from lspump.io import atomic_write, text_writer

    atomic_write(tmp_path / "out.csv", text_writer("x\n"))
    assert sorted(f.name for f in tmp_path.iterdir()) == ["child.py", "out.csv"]


def test_cli_killed_simulate_temp_cleaned_by_next_simulate(tmp_path, cli):
    """The issue's case: a hidden 0-byte temporary of `simulate --out` left by a kill."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    stale = tmp_path / f".run.csv.lspump-{p.pid}-q1w2e3r4.tmp"
    stale.write_bytes(b"")
    r = cli("simulate", "--t-end", "0.05", "--out", "run.csv", "-q")
    assert r.exit_code == 0, r.output
    assert sorted(f.name for f in tmp_path.iterdir()) == ["run.csv"]
