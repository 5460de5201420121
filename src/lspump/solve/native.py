"""Native CVODES path: the model's CasADi-generated C code and a small C driver of SUNDIALS
CVODES (the copy inside CasADi's wheel), compiled once per machine and cached.

Why: CasADi's own CVODES interface cannot switch on CVODES's *stability limit detection*
(STALD, ``CVodeSetStabLimDet``). BDF orders 3-5 are unstable for a lightly damped mode when
``h·λ`` falls in a band near the imaginary axis; for the thesis set the PDFCV mode
-10.6 ± 876j rad/s (damping ratio 0.012) is unstable at orders 3-5 for steps of about
0.44-10.6 ms and the pressure mode -103 ± 5044j rad/s for 0.09-1.8 ms (roots of the BDF
characteristic polynomial). Once a transient has decayed CVODES grows its step into that band
and the integration settles into a spurious ~190 Hz spool-velocity oscillation at tolerance
level (measured: 6e-6 m/s, 7e-5 of the run's peak, with 2-3x more steps than needed; a restart
from the same state at the reference's tight tolerance decays). STALD detects the instability
from the error estimates and lowers the order: the artefact and its steps disappear.

The driver (``data/cvodes_driver.c``): BDF + Newton; the linear systems ``(I - γJ) x = r`` are
solved by GMRES preconditioned with the LU of the same matrix built from the exact AD Jacobian
(one Krylov iteration when the preconditioner is current, as a direct solve); inputs are
interpolated linearly in a table on the output grid inside the right-hand side; a stop time at
the end of the table. Per step it costs ~1 us against ~4 us through CasADi's interface.

Needs a C compiler (``cc``/``gcc``) and CasADi's shared SUNDIALS libraries (Linux, macOS);
:func:`unavailable_reason` says why not where they are missing, and the
:class:`~lspump.solve.solver.Solver` then falls back to CasADi's CVODES interface with a warning.

The compiled library is cached in :func:`cache_dir` beside a SHA-256 of its bytes; a library
whose bytes do not match (truncated by a full disk, overwritten, corrupted) or that fails to
load is deleted and rebuilt, never loaded.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from ..errors import SolverError
from ..model import equations as model

__all__ = [
    "available",
    "unavailable_reason",
    "cache_dir",
    "library",
    "run",
    "explain",
    "CV_FLAGS",
    "generate_c",
    "load_compiled",
]

_LIBS: dict = {}
_LOCK = threading.Lock()
_FLAGS = ["-O2", "-shared", "-fPIC"]

#: CVODES return flags (cvodes.h of the SUNDIALS 2.x that CasADi bundles) and what they mean
CV_FLAGS = {
    -1: "too much work (max_steps reached)",
    -2: "too much accuracy requested",
    -3: "error test failed repeatedly (or |h| = hmin)",
    -4: "Newton convergence failed repeatedly",
    -5: "linear solver initialisation failed",
    -6: "linear solver setup failed",
    -7: "linear solve failed",
    -8: "right-hand side failed unrecoverably",
    -9: "right-hand side failed at the first call",
    -10: "repeated recoverable right-hand side errors (NaN/inf in the model)",
    -11: "right-hand side failed after a recoverable error",
    -12: "root function failed",
    -20: "out of memory",
    -21: "no CVODES memory",
    -22: "bad input",
    -23: "not initialised",
    -24: "bad derivative order",
    -25: "bad time",
    -26: "bad output vector",
    -27: "start and end time too close",
    -41: "sensitivity right-hand side failed",
    -42: "sensitivity right-hand side failed at the first call",
    -43: "repeated recoverable sensitivity right-hand side errors",
    -100: "driver: too many states",
}

#: the same flags by name, as CasADi's interface reports them
CV_NAMES = {
    "CV_TOO_MUCH_WORK": -1,
    "CV_TOO_MUCH_ACC": -2,
    "CV_ERR_FAILURE": -3,
    "CV_CONV_FAILURE": -4,
    "CV_LINIT_FAIL": -5,
    "CV_LSETUP_FAIL": -6,
    "CV_LSOLVE_FAIL": -7,
    "CV_RHSFUNC_FAIL": -8,
    "CV_FIRST_RHSFUNC_ERR": -9,
    "CV_REPTD_RHSFUNC_ERR": -10,
    "CV_UNREC_RHSFUNC_ERR": -11,
    "CV_RTFUNC_FAIL": -12,
    "CV_ILL_INPUT": -22,
}


def explain(message: str) -> str:
    """A CVODES error message with the flag name replaced by what it means.

    Parameters
    ----------
    message : str
        A CVODES error message.
    """
    for name, flag in CV_NAMES.items():
        if name in message:
            return f"{name}: {CV_FLAGS[flag]}"
    return message


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def _casadi_libs() -> tuple[Path, list[str]] | None:
    import casadi as ca

    d = Path(ca.__file__).parent
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    names = [f"libcasadi_integrator_cvodes{suffix}", f"libcasadi_sundials_common{suffix}"]
    if not all((d / n).exists() for n in names):
        return None
    # the driver is written against the SUNDIALS 2.x API that CasADi 3.x bundles (CVSpgmr was
    # removed in SUNDIALS 3, CVodeSetIterType in 4): another API means "not available"
    try:
        lib = ctypes.CDLL(str(d / names[0]))
    except OSError:
        return None
    if not all(hasattr(lib, sym) for sym in ("CVSpgmr", "CVodeSetIterType", "CVodeSetStabLimDet")):
        return None
    return d, names


_AVAILABLE: list = []


def unavailable_reason() -> str | None:
    """``None`` where the native driver can be built here, else why not."""
    if not _AVAILABLE:
        if sys.platform == "win32":
            why = "not supported on Windows"
        elif _compiler() is None:
            why = "no C compiler found (install gcc or set CC)"
        elif _casadi_libs() is None:
            why = "CasADi's bundled SUNDIALS lacks the 2.x API the driver is written for"
        else:
            why = None
        _AVAILABLE.append(why)
    return _AVAILABLE[0]


def available() -> bool:
    """A C compiler and CasADi's SUNDIALS 2.x libraries are present (Linux/macOS)."""
    return unavailable_reason() is None


def cache_dir() -> Path:
    """Directory of compiled integrators reused across processes: ``$LSPUMP_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/lspump``, else ``~/.cache/lspump``. Delete it at any time."""
    env = os.environ.get("LSPUMP_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "lspump"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified(path: Path) -> bool:
    """The cached library exists and its bytes match the recorded SHA-256."""
    sig = path.with_name(path.name + ".sha256")
    try:
        return path.is_file() and sig.read_text().strip() == _digest(path)
    except OSError:
        return False


def _discard(path: Path) -> None:
    for q in (path, path.with_name(path.name + ".sha256")):
        try:
            q.unlink()
        except OSError:
            pass


def generate_c(
    functions, driver: str, defines: str = "", shared: tuple[str, ...] = ("dense_lu.c",)
) -> str:
    """C source of CasADi ``functions`` (one translation unit) followed by ``defines``, the
    shared C files ``shared`` and the driver file ``driver`` of this package.

    Parameters
    ----------
    functions : sequence of casadi.Function
        The functions generated as C.
    driver : str
        The driver's C file in this package (``"cvodes_driver.c"``, ``"cvodes_flow.c"``).
    defines : str
        C preprocessor lines placed before the driver.
    shared : tuple of str
        Shared C files of this package placed before the driver.
    """
    from importlib import resources

    import casadi as ca

    with tempfile.TemporaryDirectory(prefix="lspump-cg-") as tmp:
        cg = ca.CodeGenerator("lsp_model.c", {"with_header": False, "casadi_int": "long long"})
        for fn in functions:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        code = Path(tmp, "lsp_model.c").read_text()
    here = resources.files("lspump.solve")
    return (
        code
        + "\n"
        + defines
        + "#include <math.h>\n"
        + "".join((here / name).read_text() for name in shared)
        + (here / driver).read_text()
    )


def _source(load_model: str) -> tuple[str, int]:
    """C source: CasADi-generated f(z, u, c) and dense ∂f/∂z on the scaled states, + driver."""
    import casadi as ca

    m = model.compiled(load_model)
    S = model.state_scale(load_model)
    z = ca.SX.sym("z", m.n_x)
    ode = ca.substitute(m.ode, m.x, z * S) / S
    f = ca.Function("lsp_f", [z, m.u, m.c], [ode])
    jac = ca.Function("lsp_jac", [z, m.u, m.c], [ca.densify(ca.jacobian(ode, z))])
    # the driver's fixed arrays: 16 states, 3 inputs, 4096 + 64 work entries; a larger
    # system gets its own sizes (the thesis's circuits keep the defaults: the same source)
    sizes = ""
    n_u = m.u.shape[0]
    sz_w = max(fn.sz_w() for fn in (f, jac))
    sz_iw = max(fn.sz_iw() for fn in (f, jac))
    if m.n_x > 16:
        sizes += f"#define NXMAX {m.n_x}\n"
    if n_u != 3:
        sizes += f"#define LSP_NU {n_u}\n"
    if sz_w > 4096:
        sizes += f"#define LSP_SZ_W {sz_w}\n"
    if sz_iw > 64:
        sizes += f"#define LSP_SZ_IW {sz_iw}\n"
    for fn in (f, jac):
        if fn.sz_arg() > 8 or fn.sz_res() > 8:
            raise RuntimeError("model too large for the native driver's argument arrays")
    return generate_c(
        (f, jac), "cvodes_driver.c", sizes + "#define LSP_F lsp_f\n#define LSP_JAC lsp_jac\n"
    ), m.n_x


def _build(src: str, path: Path, libs, cc: str) -> Path:
    """Compile ``src`` to ``path`` (atomically, with its SHA-256 beside it); an unwritable cache
    builds in a temporary folder for this process only. Returns the library's path."""
    folder = path.parent
    scratch = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    except OSError:
        work = scratch = Path(tempfile.mkdtemp(prefix="lspump-native-"))
        path = work / path.name
    try:
        (work / "lsp.c").write_text(src)
        out = work / ("new-" + path.name)
        cmd = [
            cc,
            *_FLAGS,
            str(work / "lsp.c"),
            "-o",
            str(out),
            f"-L{libs[0]}",
            *[f"-l:{n}" if sys.platform != "darwin" else str(libs[0] / n) for n in libs[1]],
            f"-Wl,-rpath,{libs[0]}",
            "-lm",
        ]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compiling the native driver failed: {r.stderr[-500:]}")
        sig = work / (path.name + ".sha256")
        sig.write_text(_digest(out))
        os.replace(out, path)
        os.replace(sig, path.with_name(path.name + ".sha256"))
    finally:
        if scratch is None:
            shutil.rmtree(work, ignore_errors=True)
    return path


def load_compiled(tag: str, src: str):
    """The shared library of C source ``src``, from the cache folder (:func:`cache_dir`) after
    checking its SHA-256, or compiled there first. The file name carries ``tag`` and a hash of
    the source, the CasADi version, the compiler and its flags. Raises RuntimeError when it
    cannot be built or loaded (callers fall back or report).

    Parameters
    ----------
    tag : str
        Name of the library (part of its file name).
    src : str
        The C source.
    """
    import casadi as ca

    libs = _casadi_libs()
    cc = _compiler()
    if libs is None or cc is None:
        raise RuntimeError("no C compiler or no CasADi SUNDIALS libraries")
    key = hashlib.sha256((src + repr((ca.CasadiMeta.version(), _FLAGS, cc, str(libs[0])))).encode())
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    path = cache_dir() / f"{tag}-{key.hexdigest()[:20]}{suffix}"
    lib = None
    for attempt in range(2):
        if not _verified(path):
            _discard(path)
            path = _build(src, path, libs, cc)
        try:
            lib = ctypes.CDLL(str(path))
            break
        except OSError as e:
            _discard(path)  # verified bytes that do not load: rebuild once
            if attempt:
                raise RuntimeError(f"the native driver {path} does not load: {e}") from None
    if path.parent.name.startswith("lspump-native-"):  # built for this process only
        shutil.rmtree(path.parent, ignore_errors=True)
    return lib


def library(load_model: str):
    """The compiled simulation driver for ``load_model`` (``"motor"``/``"testbed"``), see
    :func:`load_compiled` (~0.6 s the first time on a machine).

    Parameters
    ----------
    load_model : str or Structure
        The model key (``p.model_key``): ``"motor"``, ``"testbed"`` or a circuit's structure.
    """
    with _LOCK:
        if load_model in _LIBS:
            return _LIBS[load_model]
        src, n_x = _source(load_model)
        lib = load_compiled(f"cvodes-native-{load_model}", src)
        D = ctypes.POINTER(ctypes.c_double)
        lib.lspump_run.restype = ctypes.c_int
        lib.lspump_run.argtypes = [
            ctypes.c_int,
            D,
            D,
            D,
            ctypes.c_int,
            ctypes.c_int,
            ctypes.c_double,
            ctypes.c_double,
            ctypes.c_double,
            ctypes.c_long,
            ctypes.c_int,
            ctypes.c_int,
            D,
            D,
        ]
        _LIBS[load_model] = (lib, n_x)
        return _LIBS[load_model]


def run(
    load_model: str,
    z0: np.ndarray,
    c: np.ndarray,
    table: np.ndarray,
    n_out: int,
    dt: float,
    rtol: float,
    atol: float,
    max_steps: int,
    *,
    stald: bool = True,
    max_order: int = 5,
) -> tuple[np.ndarray, dict]:
    """Integrate the scaled model from t = 0 over ``n_out`` output steps of ``dt`` [s].

    ``table``: inputs (the system's ``input_names``: A_o, omega_p, p_load, then the component
    inputs), one row (constant) or ``n_out + 1`` rows on the
    output grid (linear in between). Returns the scaled states at ``dt .. n_out·dt`` and the
    solver statistics. Raises :class:`SolverError` with the CVODES reason on failure.

    Parameters
    ----------
    load_model : str or Structure
        The model key (``p.model_key``): ``"motor"``, ``"testbed"`` or a circuit's structure.
    z0 : ndarray
        Scaled initial state [-] (state / state scale).
    c : ndarray
        The constants vector [SI].
    table : ndarray
        Inputs [SI] in the system's input order (A_o [m²], omega_p [rad/s], p_load [Pa],
        component inputs): one row, or ``n_out + 1`` rows.
    n_out : int
        Output steps, >= 1.
    dt : float
        Output step [s], > 0.
    rtol, atol : float
        Tolerances on the scaled states [-].
    max_steps : int
        Step budget of CVODES, >= 1.
    stald : bool
        CVODES stability limit detection.
    max_order : int
        Highest BDF order, 1 .. 5.
    """
    lib, n_x = library(load_model)
    z0 = np.ascontiguousarray(z0, dtype=float)
    c = np.ascontiguousarray(c, dtype=float)
    table = np.ascontiguousarray(np.atleast_2d(table), dtype=float)
    n_u = model.compiled(load_model).u.shape[0]
    if table.shape[1] != n_u or table.shape[0] not in (1, n_out + 1):
        raise ValueError(f"input table must be (1, {n_u}) or (n_out + 1, {n_u})")
    out = np.empty((n_out, n_x))
    st = np.zeros(8)
    D = ctypes.POINTER(ctypes.c_double)

    def ptr(a):
        return a.ctypes.data_as(D)

    flag = lib.lspump_run(
        n_x,
        ptr(z0),
        ptr(c),
        ptr(table),
        table.shape[0],
        n_out,
        dt,
        rtol,
        atol,
        int(max_steps),
        int(stald),
        int(max_order),
        ptr(out),
        ptr(st),
    )
    stats = {
        "nsteps": int(st[0]),
        "nfevals": int(st[1]),
        "nlinsetups": int(st[2]),
        "stald_order_reductions": int(st[3]),
        "t_reached": float(st[5]),
    }
    if flag != 0:
        raise SolverError(
            f"CVODES stopped at t = {st[5]:.6g} s of the piece: "
            f"{CV_FLAGS.get(flag, f'flag {flag}')}"
        )
    return out, stats
