"""Running a campaign: chunks of designs as tasks on Dask, a process pool or this process.

Engines:

``"dask"`` (default)
    :mod:`dask.distributed`: a local cluster with one single-threaded worker process per core
    (``workers=N`` to choose), or an existing cluster given its scheduler address
    (``scheduler="tcp://host:8786"``); a worker that dies has its task run again elsewhere.
``"processes"``
    a plain :class:`concurrent.futures.ProcessPoolExecutor` (spawned workers, one thread
    each), the reference the benchmark measures Dask's overhead against; a pool broken by a
    dying worker is restarted and its tasks resubmitted.
``"serial"``
    every chunk in this process (small campaigns, debugging).

The unit of work is one chunk (:attr:`CampaignSpec.chunk_size` designs, about half a second
of work, so the scheduler's per-task cost stays far below 10 %). At most ``window`` chunks are
in flight (default twice the workers): results come back to this process, each chunk is
written to the store as it finishes, and memory stays flat in the number of designs. Whatever
the engine, the number of workers or the order in which chunks finish, each design's row is
the same bits.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator

from .._check import integer, real
from .._version import __version__
from ..errors import LspumpError, LspumpTypeError
from ..results import Result
from .evaluate import evaluate_chunk
from .spec import CampaignSpec, load_spec
from .store import CampaignStore

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

    from distributed import Client

    from .analysis import CampaignSummary

__all__ = [
    "ENGINES",
    "CampaignRun",
    "run_campaign",
    "engine_runner",
    "backend",
    "default_workers",
    "scheduler_address",
    "probe_scheduler",
    "CONNECT_TIMEOUT",
]

#: seconds to wait for a scheduler to accept a connection and greet (``connect_timeout``)
CONNECT_TIMEOUT = 5.0

ENGINES = ("dask", "processes", "serial")
_THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}

Progress = Callable[[int, int], None]  # (designs done, designs in total)


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _check_workers(workers) -> int | None:
    if workers is None:
        return None
    return integer(workers, "workers", lo=1, hi=1024)


# ---------------------------------------------------------------------- scheduler addresses
_HOST = re.compile(
    r"^(?:\[[0-9A-Fa-f:.]+\]|[0-9]{1,3}(?:\.[0-9]{1,3}){3}|"
    r"[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*)$"
)
_ADDRESS_FORM = "tcp://HOST:PORT or HOST:PORT (e.g. tcp://127.0.0.1:8786), PORT in 1..65535"


def scheduler_address(address, what: str = "scheduler") -> tuple[str, str, int]:
    """``(address, host, port)`` of a Dask scheduler address given as ``tcp://HOST:PORT`` or
    ``HOST:PORT`` (HOST a name, an IPv4 address or ``[IPv6]``; PORT in 1..65535), the address
    normalised to ``tcp://HOST:PORT``. Checked without any network access; anything else is a
    clear :class:`~lspump.errors.LspumpError` naming ``what``.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``HOST:PORT``.
    what : str
        What names the address in messages (``"--scheduler"``).
    """

    def bad(why: str):
        return LspumpError(
            f"{what} {address!r}: {why}; expected {_ADDRESS_FORM}",
            argument=what,
            value=address,
            valid=_ADDRESS_FORM,
        )

    if not isinstance(address, str):
        raise LspumpTypeError(
            f"{what} must be an address text ({_ADDRESS_FORM}), got {type(address).__name__}",
            argument=what,
            value=address,
            valid=_ADDRESS_FORM,
        )
    a = address.strip()
    if not a:
        raise bad("empty address")
    if "://" in a:
        scheme, a = a.split("://", 1)
        if scheme.lower() != "tcp":
            raise bad(f"the protocol {scheme!r} is not supported (only tcp)")
    if "/" in a or "?" in a or "#" in a:
        raise bad("a path or query after the port")
    host, sep, port_text = a.rpartition(":")
    if not sep:
        raise bad("no port")
    if not host:
        raise bad("no host")
    if ":" in host and not host.startswith("["):
        raise bad("an IPv6 host must be in brackets, [::1]:8786")
    if not _HOST.match(host):
        raise bad(f"{host!r} is not a host name or IP address")
    if host[0].isdigit() and not host.startswith("[") and "." in host:
        if host.replace(".", "").isdigit() and any(int(x) > 255 for x in host.split(".")):
            raise bad(f"{host!r} is not an IPv4 address")
    if not port_text.isdigit():
        raise bad(f"the port {port_text!r} is not a whole number")
    port = int(port_text)
    if not 1 <= port <= 65535:
        raise bad(f"the port {port} is outside 1..65535")
    return f"tcp://{host}:{port}", host.strip("[]"), port


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT, what: str = "scheduler") -> str:
    """Check that a Dask scheduler answers at ``address`` before a client is started: a TCP
    connection within ``timeout`` [s], then the scheduler's greeting (Dask's protocol: the
    server speaks first, an 8-byte frame length and a small message). Something else
    listening there (a web server, another service) is refused here, before Dask would read its
    bytes as a frame length (b"HTTP/1.1" is a 3.5 EiB frame). Returns the normalised address.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``HOST:PORT``.
    timeout : float
        How long to wait for the connection and the greeting [s], > 0.
    what : str
        What names the address in messages (``"--scheduler"``).
    """
    import socket
    import struct

    timeout = real_timeout(timeout)
    addr, host, port = scheduler_address(address, what)
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except socket.gaierror as e:
        raise LspumpError(
            f"{what} {address}: cannot reach a Dask scheduler: cannot resolve the host {host!r} ({e.strerror or e})"
        ) from None
    except (socket.timeout, TimeoutError):
        raise LspumpError(
            f"{what} {address}: cannot reach a Dask scheduler: no answer within {timeout:g} s "
            "(connect_timeout); is the "
            "scheduler running and the address right?"
        ) from None
    except OSError as e:
        raise LspumpError(
            f"{what} {address}: cannot reach a Dask scheduler: cannot connect "
            f"({e.strerror or e}); is a Dask scheduler "
            "running there ('dask scheduler --port PORT')?"
        ) from None
    with sock:
        head = b""
        closed = False
        try:
            sock.settimeout(timeout)
            while len(head) < 8:
                b = sock.recv(8 - len(head))
                if not b:
                    closed = True
                    break
                head += b
        except (socket.timeout, TimeoutError):
            pass
        except OSError as e:
            raise LspumpError(
                f"{what} {address}: cannot reach a Dask scheduler: the connection failed "
                f"({e.strerror or e})"
            ) from None
    if len(head) < 8:
        raise LspumpError(
            f"{what} {address}: cannot reach a Dask scheduler: something listens there but "
            "did not greet as a Dask scheduler "
            f"within {timeout:g} s ({'it closed the connection' if closed else 'silent'}); "
            "not a Dask scheduler?"
        )
    (n,) = struct.unpack("<Q", head)
    if not 0 < n <= 1 << 24:
        raise LspumpError(
            f"{what} {address}: cannot reach a Dask scheduler: not a Dask scheduler (it "
            f"answered {head!r}, not a Dask "
            "frame)"
        )
    return addr


def real_timeout(timeout) -> float:
    """``connect_timeout`` checked: seconds in (0, 600]."""
    return real(timeout, "connect_timeout", lo=0.0, hi=600.0, lo_open=True, unit="s")


# ---------------------------------------------------------------------- backends
class _Serial:
    name = "serial"
    workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def imap_unordered(self, fn, tasks: Iterable[tuple], window: int) -> Iterator:
        for key, args in tasks:
            pending: list = []
            with _deferred_signals(pending):
                res = fn(*args)
            yield key, res  # written by the caller before the interrupt goes on
            for handler, signum in pending:
                _redeliver(handler, signum)


_DEFERRED = ("SIGINT", "SIGTERM")


@contextlib.contextmanager
def _deferred_signals(pending: list):
    """In the main thread: Ctrl-C / SIGTERM arriving during a chunk are held until the chunk is
    finished and written (a signal that lands inside a CasADi call would otherwise surface as
    an unrelated error); a second one acts at once."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old: dict[int, Any] = {}

    def hold(signum, frame):  # noqa: ARG001
        pending.append((old[signum], signum))
        for s_, h in old.items():  # the next one is not held
            signal.signal(s_, h)

    for name in _DEFERRED:
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        h = signal.getsignal(sig)
        if h is None:  # installed outside Python: leave it
            continue
        old[sig] = h
        signal.signal(sig, hold)
    try:
        yield
    finally:
        for s_, h in old.items():
            signal.signal(s_, h)


def _redeliver(handler, signum: int) -> None:
    import signal

    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)


def _restore_env(env: dict) -> None:
    for k in set(os.environ) - set(env):
        del os.environ[k]
    for k, v in env.items():
        if os.environ.get(k) != v:
            os.environ[k] = v


@contextlib.contextmanager
def _thread_env():
    """One BLAS/OpenMP thread in the worker processes spawned meanwhile (as Dask's nanny)."""
    old = {k: os.environ.get(k) for k in _THREAD_ENV}
    os.environ.update(_THREAD_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Pool:
    name = "processes"

    def __init__(self, workers: int | None):
        self.workers = workers or default_workers()
        self._env = None
        self.pool: ProcessPoolExecutor | None = None

    @property
    def executor(self) -> ProcessPoolExecutor:
        """The running pool (inside the ``with`` block)."""
        if self.pool is None:
            raise LspumpError("the process pool is used outside its 'with' block")
        return self.pool

    def _start(self):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(
            self.workers, mp_context=multiprocessing.get_context("spawn")
        )

    def __enter__(self):
        self._env = _thread_env()
        self._env.__enter__()
        self._start()
        return self

    def __exit__(self, *exc):
        try:
            if self.pool is not None:
                self.pool.shutdown(wait=exc[0] is None, cancel_futures=True)
        finally:
            self._env.__exit__(*exc)
        return False

    def imap_unordered(self, fn, tasks: Iterable[tuple], window: int) -> Iterator:
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        it = iter(tasks)
        running: dict = {}
        restarts = 0

        def fill():
            while len(running) < window:
                try:
                    key, args = next(it)
                except StopIteration:
                    return
                running[self.executor.submit(fn, *args)] = (key, args)

        fill()
        while running:
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            lost = []
            for fut in finished:
                key, args = running.pop(fut)
                try:
                    res = fut.result()
                except BrokenProcessPool:  # a worker died: its tasks run again
                    lost.append((key, args))
                    continue
                yield key, res
            if lost:
                restarts += 1
                if restarts > 3:
                    raise LspumpError(
                        "process pool: workers keep dying (3 restarts); see the "
                        "system log (out of memory?)"
                    )
                lost += list(running.values())
                running.clear()
                self.executor.shutdown(wait=False, cancel_futures=True)
                self._start()
                for key, args in lost:
                    running[self.executor.submit(fn, *args)] = (key, args)
            fill()


class _Dask:
    name = "dask"

    def __init__(
        self, workers: int | None, scheduler: str | None, connect_timeout: float = CONNECT_TIMEOUT
    ):
        self.n_requested = workers
        self.scheduler = scheduler
        self.connect_timeout = connect_timeout
        self.cluster: Any = None
        self.client: Client | None = None
        self.workers = 0

    @property
    def connected(self) -> Client:
        """The client (inside the ``with`` block)."""
        if self.client is None:
            raise LspumpError("the Dask client is used outside its 'with' block")
        return self.client

    def __enter__(self):
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - a dependency
            raise LspumpError(
                "the dask engine needs dask.distributed (pip install 'dask[distributed]')"
            ) from None
        if self.scheduler:
            address = probe_scheduler(self.scheduler, self.connect_timeout, "--scheduler")
            try:
                self.client = Client(address, timeout=f"{self.connect_timeout}s")
            except (OSError, TimeoutError, ValueError) as e:
                raise LspumpError(
                    f"--scheduler {self.scheduler}: cannot reach a Dask scheduler ({e})"
                ) from None
            try:
                self.client.wait_for_workers(1, timeout=30)
            except (TimeoutError, OSError):
                self.client.close()
                raise LspumpError(
                    f"--scheduler {self.scheduler}: the cluster has no workers "
                    "(start some with 'dask worker ADDRESS')"
                ) from None
            self.workers = len(self.client.scheduler_info(n_workers=-1)["workers"])
        else:
            import dask

            n = self.n_requested or default_workers()
            # Dask's nanny fixes glibc's malloc trim threshold in its workers (64 KiB), which
            # turns off glibc's dynamic mmap threshold: every MB-sized NumPy temporary of the
            # frequency scans is then mmap'd and page-faulted anew, and the analysis takes
            # 1.6x the CPU time (measured). lspump's workers keep glibc's default. The nanny
            # also writes its variables into this process's environment: restored after.
            env = dict(os.environ)
            pre = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
            pre["MALLOC_TRIM_THRESHOLD_"] = None
            # no statistical profiler (it samples the task thread's stack every 10 ms, taking
            # the GIL from it), the event loop's ticks and monitors slower (each wake-up
            # takes the GIL from the computing thread: ~10 % of the task CPU measured), and
            # no memory limit (the workers' memory is flat and small)
            cfg = {
                "distributed.nanny.pre-spawn-environ": pre,
                "distributed.worker.profile.enabled": False,
                "distributed.admin.tick.interval": "1s",
                "distributed.admin.system-monitor.interval": "2s",
            }
            try:
                with dask.config.set(cfg):
                    self.cluster = LocalCluster(
                        n_workers=n,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.ERROR,
                        host="127.0.0.1",
                        memory_limit=0,
                    )
            finally:
                _restore_env(env)
            self.client = Client(self.cluster)
            self.workers = n
        return self

    def __exit__(self, *exc):
        with contextlib.suppress(Exception):
            if self.client is not None:
                self.client.close(timeout=10)
        with contextlib.suppress(Exception):
            if self.cluster is not None:
                self.cluster.close(timeout=10)
        return False

    def imap_unordered(self, fn, tasks: Iterable[tuple], window: int) -> Iterator:
        from distributed import as_completed

        it = iter(tasks)
        keys: dict = {}
        ac = as_completed()
        tag = f"{int(time.time() * 1e3):x}-{os.getpid()}"

        def submit_one() -> bool:
            try:
                key, args = next(it)
            except StopIteration:
                return False
            fut = self.connected.submit(
                fn, *args, key=f"lspump-chunk-{key}-{tag}", pure=False, retries=2
            )
            keys[fut.key] = key
            ac.add(fut)
            return True

        for _ in range(window):
            if not submit_one():
                break
        from distributed import KilledWorker

        for fut in ac:
            try:
                res = fut.result()
            except KilledWorker:
                raise LspumpError(
                    f"chunk {keys.get(fut.key)}: the workers running it died "
                    "again and again (a crash in one of its designs, or out of "
                    "memory?); the chunks done so far are in the store"
                ) from None
            key = keys.pop(fut.key)
            fut.release()
            yield key, res
            submit_one()


def backend(
    engine: str = "dask",
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
):
    """The context manager of an engine (see the module docstring); ``.workers`` is the number
    of workers, ``.imap_unordered(fn, [(key, args), ...], window)`` yields ``(key, fn(*args))``
    as tasks finish. ``scheduler``: ``tcp://HOST:PORT`` or ``HOST:PORT``, checked here
    (before any work); ``connect_timeout`` [s]: how long to wait for it to answer.

    Parameters
    ----------
    engine : {"dask", "processes", "serial"}
        Where the tasks run (see the module docstring).
    workers : int, optional
        Worker processes, >= 1; default one per core.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:PORT`` or ``HOST:PORT``); default a
        local cluster.
    connect_timeout : float
        How long to wait for the scheduler to answer [s], > 0.
    """
    if engine not in ENGINES:
        raise LspumpError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    workers = _check_workers(workers)
    connect_timeout = real_timeout(connect_timeout)
    if scheduler is not None:
        scheduler = scheduler_address(scheduler, "scheduler")[0]
        if engine != "dask":
            raise LspumpError("a scheduler address needs the dask engine")
        if workers is not None:
            raise LspumpError(
                "give either a scheduler address (an existing cluster) or a "
                "number of local workers, not both"
            )
    if engine == "serial":
        return _Serial()
    import multiprocessing

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise LspumpError(
            "a campaign was started while a worker process imported the main script: in a "
            "script, call run_campaign (or sweep with a runner) under "
            "'if __name__ == \"__main__\":' (worker processes are spawned and import it)"
        )
    if engine == "processes":
        return _Pool(workers)
    return _Dask(workers, scheduler, connect_timeout)


def engine_runner(
    engine: str = "dask",
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> Callable:
    """A runner for :func:`lspump.stability.sweeps.sweep` (``runner=``): the sweep's blocks of
    designs on this engine, results in task order (arguments as :func:`backend`).

    Parameters
    ----------
    engine : {"dask", "processes", "serial"}
        Where the tasks run (see the module docstring).
    workers : int, optional
        Worker processes, >= 1; default one per core.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:PORT`` or ``HOST:PORT``); default a
        local cluster.
    connect_timeout : float
        How long to wait for the scheduler to answer [s], > 0.
    """
    be = backend(engine, workers, scheduler, connect_timeout)  # checks the arguments now

    def run(fn, tasks, progress=None):
        out: dict = {}
        with be as b:
            for i, res in b.imap_unordered(fn, list(enumerate(tasks)), max(2 * b.workers, 4)):
                out[i] = res
                if progress is not None:
                    progress(len(out), len(tasks))
        return [out[i] for i in range(len(tasks))]

    return run


# ---------------------------------------------------------------------- a run
@dataclass
class CampaignRun(Result):
    """What one :func:`run_campaign` did, and the campaign's summary after it."""

    store: Path
    spec: CampaignSpec
    n_computed: int
    n_reused: int
    wall_seconds: float
    workers: int
    engine: str
    complete: bool
    summary_: CampaignSummary | None = None
    compute_seconds: float = 0.0  #: the part of wall_seconds after the workers were ready

    @property
    def n_designs(self) -> int:
        return self.spec.n_designs

    def to_dict(self) -> dict:
        """The ``lspump campaign run --json`` contract, with the spec and the saved
        ``fields`` that :meth:`from_dict` rebuilds the run's record from."""
        from ..results import saved_fields
        from .result import spec_document

        return {
            "store": str(self.store),
            "spec_hash": self.spec.spec_hash,
            "name": self.spec.name,
            "n_designs": self.n_designs,
            "n_computed": self.n_computed,
            "n_reused": self.n_reused,
            "wall_seconds": self.wall_seconds,
            "compute_seconds": self.compute_seconds,
            "workers": self.workers,
            "engine": self.engine,
            "complete": self.complete,
            "summary": None if self.summary_ is None else self.summary_.to_dict(),
            **spec_document(self.spec),
            **saved_fields(self, skip=("spec",)),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "CampaignRun":
        """The run's record from its :meth:`to_dict` document (:meth:`to_frame` and
        :meth:`plot` read the store it names)."""
        from ..results import from_saved_fields
        from .result import spec_from_document

        return from_saved_fields(cls, d, spec=spec_from_document(d, cls.__name__))

    def summary(self) -> str:
        s = self.summary_
        lines = [
            f"campaign {self.spec.name or self.spec.spec_hash[:12]}: {self.n_designs} "
            f"designs, {self.n_computed} computed, {self.n_reused} reused, "
            f"{self.wall_seconds:.1f} s on {self.workers} {self.engine} worker(s)"
        ]
        if s is not None and s.fraction_unstable is not None and s.ci95 is not None:
            lo, hi = s.ci95
            lines.append(
                f"  unstable (eigenvalues): {s.n_unstable} of {s.n_analysed} = "
                f"{100 * s.fraction_unstable:.2f} % (95 % CI {100 * lo:.2f} .. "
                f"{100 * hi:.2f} %)"
            )
        if not self.complete:
            lines.append("  incomplete: run again to finish")
        return "\n".join(lines)

    def to_frame(self):
        return CampaignStore.open(self.store).read()

    def plot(self):
        from .result import load_campaign

        return load_campaign(self.store).plot()


def run_campaign(
    spec: CampaignSpec | str | os.PathLike,
    store: str | os.PathLike,
    *,
    engine: str = "dask",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
    window: int | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> CampaignRun:
    """Run (or resume) the campaign ``spec`` (a :class:`CampaignSpec` or a spec file) into
    the store folder ``store``.

    Chunks already in the store are reused; the others are computed on ``engine`` (see the
    module docstring) and written as each finishes. ``progress(done, total)`` [designs] is
    called after every chunk. Interrupted (Ctrl-C, SIGTERM once the CLI's handler is
    installed), the chunks written so far stay; run again to finish. Raises
    :class:`~lspump.errors.LspumpError` for a store holding another spec.

    Parameters
    ----------
    spec : CampaignSpec, str or path-like
        The campaign: a spec or a spec file.
    store : str or path-like
        The store folder (created, or resumed when it holds the same spec).
    engine : {"dask", "processes", "serial"}
        Where the chunks run (see the module docstring).
    workers : int, optional
        Worker processes, >= 1; default one per core.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); default a local cluster.
    progress : callable, optional
        ``progress(done, total)`` [designs] after every chunk.
    window : int, optional
        Chunks in flight at most, >= 1; default twice the workers.
    connect_timeout : float
        Seconds [s] to wait for ``scheduler`` to accept the connection and greet, in (0, 600].
    """
    if not isinstance(spec, CampaignSpec):
        spec = load_spec(spec)
    if progress is not None and not callable(progress):
        raise LspumpTypeError("run_campaign: progress must be callable progress(done, total)")
    if not isinstance(store, (str, os.PathLike)) or not str(store).strip():
        raise LspumpTypeError(
            f"run_campaign: store must be a folder path, got {store!r}",
            argument="store",
            value=store,
        )
    if window is not None:
        window = integer(window, "window", lo=1)
    be = backend(engine, workers, scheduler, connect_timeout)  # errors before the store exists
    st = CampaignStore.probe(store, spec)  # another spec refused before any work
    t0 = time.perf_counter()
    record = {
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "engine": engine,
        "lspump_version": __version__,
        "pid": os.getpid(),
    }
    computed = 0
    n_workers = 0
    total = spec.n_designs
    status = "complete"
    if st is not None and st.complete:
        be = _Serial()  # nothing to compute: no cluster
    n_reused = 0
    with contextlib.ExitStack() as stack:
        if st is not None:  # one writer at a time: refused before a cluster starts
            stack.enter_context(st.lock())
        b = stack.enter_context(be)  # an unreachable cluster fails here, before a store exists
        t_ready = time.perf_counter()
        n_workers = b.workers
        record["workers"] = n_workers
        if st is None:
            st = CampaignStore.create_or_open(store, spec)
            stack.enter_context(st.lock())
        st.clean_temporaries()
        damaged = st.damaged_chunks()  # recomputed below, as missing chunks are
        if damaged:
            import warnings

            from ..errors import StoreDamageWarning

            record["damaged_chunks"] = sorted(damaged)
            warnings.warn(
                st.damage_text(damaged, recomputed=True), StoreDamageWarning, stacklevel=2
            )
        done = st.done_chunks()
        n_reused = st.designs_done(done)
        pending = [k for k in range(spec.n_chunks) if k not in done]
        try:
            if pending:
                w = window or max(2 * n_workers, 4)
                if progress is not None:
                    progress(n_reused, total)
                tasks = ((k, (spec, k)) for k in pending)
                for k, table in b.imap_unordered(evaluate_chunk, tasks, w):
                    st.write_chunk(k, table)
                    computed += table.num_rows
                    if progress is not None:
                        progress(n_reused + computed, total)
        except BaseException as e:
            status = f"interrupted ({type(e).__name__})"
            raise
        finally:
            t_end = time.perf_counter()
            wall, compute = t_end - t0, t_end - t_ready
            record.update(
                ended=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                status=status,
                n_computed=computed,
                n_reused=n_reused,
                wall_seconds=wall,
                compute_seconds=compute,
            )
            with contextlib.suppress(OSError):
                st.record_run(record)
    from .analysis import summarize, summary_columns

    complete = st.complete
    summ = summarize(st.read(summary_columns(st.spec)), st.spec)
    return CampaignRun(
        st.path, spec, computed, n_reused, wall, n_workers, engine, complete, summ, compute
    )
