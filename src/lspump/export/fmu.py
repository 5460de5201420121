"""FMU export: the model as an FMI model-exchange FMU for Simulink, Amesim, OpenModelica,
Dymola, fmpy, ... (docs/fmu.md).

The FMU is built from the CasADi-generated C code of the same equations every lspump path uses
(:func:`lspump.model.equations.equations`): the right-hand side f(x, u, c) (Eqs. 4-22), the
output signals and the exact AD Jacobian of both, behind a small FMI wrapper in C
(``fmi_core.c`` with ``fmi2_wrapper.c`` or ``fmi3_wrapper.c``), compiled with the system compiler (``$CC``, else
``cc``/``gcc``) into one self-contained shared library: no Python, no CasADi and no SUNDIALS
inside; the importing tool integrates it. The C source ships in the FMU (``sources/``) so a
tool on another platform can compile it.

* FMI 2.0 (default) and FMI 3.0, model exchange only;
* inputs: FCV area ``A_o`` [m²], pump speed ``omega_p`` [rad/s] (and ``p_load`` [Pa] in the
  test-bed mode); outputs: every state and every output signal (swash angle, margin
  pressure, flows, flow force, swivel torque); parameters: the model constants
  (``CONSTANT_NAMES``), tunable; state nominals = ``STATE_SCALE`` (tolerances scale by them);
* the exact Jacobian through ``fmi2GetDirectionalDerivative`` / ``fmi3GetDirectionalDerivative``;
* start state: the Ch. 4.1 rest state (default) or the operating point (``start="equilibrium"``).

Derived constants are computed from the parameter set at build time (``--set`` there): the
FMU's parameters are the equation coefficients themselves, so e.g. the margin is tuned through
``x_null`` (= margin·A_A/k_spool − x_p) and a new ``m_spool`` does not update the stop damping
``c_ss``; the bias-spring pre-load ``y_p`` is derived once, at build time.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._check import choice, positive
from .._version import __version__
from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from .model_description import (
    FmuVariable,
    input_indices,
    model_description_xml,
    output_names,
    variables,
)

__all__ = ["FMI_VERSIONS", "FmuExport", "build_fmu", "compiler", "platform_folder"]

FMI_VERSIONS = ("2.0", "3.0")
_FLAGS = ["-O2", "-shared", "-fPIC", "-fvisibility=hidden"]
_WRAPPER = {"2.0": "fmi2_wrapper.c", "3.0": "fmi3_wrapper.c"}


def compiler() -> str | None:
    """The C compiler FMUs are built with: ``$CC``, else ``cc``, else ``gcc`` (None: none)."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def platform_folder(fmi_version: str) -> tuple[str, str]:
    """``(binaries sub-folder, shared-library suffix)`` of this machine for an FMI version.

    Parameters
    ----------
    fmi_version : {"2.0", "3.0"}
        The FMI standard (its platform folder names differ).
    """
    mach = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64", "aarch64": "aarch64"}.get(
        mach, mach
    )
    if sys.platform.startswith("linux"):
        return ("linux64" if fmi_version == "2.0" else f"{arch}-linux"), ".so"
    if sys.platform == "darwin":
        return ("darwin64" if fmi_version == "2.0" else f"{arch}-darwin"), ".dylib"
    raise LspumpError(
        f"FMU export builds binaries on Linux and macOS only (this is "
        f"{sys.platform}); the FMU's C sources compile elsewhere"
    )


@dataclass
class FmuExport(Result):
    """What :func:`build_fmu` wrote: the FMU file and its interface."""

    path: Path
    fmi_version: str
    model_identifier: str
    guid: str
    parameter_set: str
    start: str
    load_model: str
    variables: list[FmuVariable] = field(repr=False)
    build_seconds: float = 0.0
    platform: str = ""

    def by_causality(self, causality: str) -> list[FmuVariable]:
        """The FMU's variables of one causality, in the order of the model description.

        Parameters
        ----------
        causality : {"parameter", "input", "output", "local", "independent"}
            The FMI causality of the variables wanted.
        """
        return [v for v in self.variables if v.causality == causality]

    def to_dict(self) -> dict:
        """The ``lspump export-fmu --json`` document."""
        return {
            "path": str(self.path),
            "fmi_version": self.fmi_version,
            "model_identifier": self.model_identifier,
            "guid": self.guid,
            "parameter_set": self.parameter_set,
            "start": self.start,
            "load_model": self.load_model,
            "platform": self.platform,
            "size_bytes": self.path.stat().st_size if self.path.exists() else None,
            "build_seconds": self.build_seconds,
            "inputs": [v.name for v in self.by_causality("input")],
            "outputs": [v.name for v in self.by_causality("output")],
            "states": [v.name for v in self.variables if v.nominal is not None],
            "parameters": {v.name: v.start for v in self.by_causality("parameter")},
            **saved_fields(self),
        }

    def summary(self) -> str:
        d = self.to_dict()
        return (
            f"FMI {self.fmi_version} model-exchange FMU {self.path} ({self.model_identifier}, "
            f"{self.parameter_set or 'parameters'}, {self.platform}, start {self.start}): "
            f"inputs {', '.join(d['inputs'])}; {len(d['outputs'])} outputs "
            f"({', '.join(d['outputs'])}); {len(d['parameters'])} tunable parameters; exact "
            f"directional derivatives; built in {self.build_seconds:.2f} s"
        )

    def to_frame(self):
        """One row per FMU variable: name, value reference, causality, unit, start, meaning."""
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "name": v.name,
                    "valueReference": v.vr,
                    "causality": v.causality,
                    "variability": v.variability,
                    "unit": v.unit,
                    "start": v.start,
                    "description": v.description,
                }
                for v in self.variables
            ]
        )

    def plot(self):
        """Bar chart of the FMU's variables by causality."""
        from ..plotting.common import new_figure

        fig, ax = new_figure(1, 1, figsize=(5, 3))
        kinds = ["input", "output", "parameter", "local"]
        ax.bar(kinds, [len(self.by_causality(k)) for k in kinds])
        ax.set_ylabel("variables [count]")
        ax.set_title(f"{self.model_identifier}: FMI {self.fmi_version} interface", fontsize=9)
        return fig


def _identifier(text: str) -> str:
    s = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in text)
    if not s or not (s[0].isalpha() or s[0] == "_"):
        s = "lspump_" + s
    return s[:60]


def _c_array(name: str, values, ctype: str = "double") -> str:
    vals = ", ".join(repr(float(v)) if ctype == "double" else str(int(v)) for v in values)
    return f"static const {ctype} {name}[] = {{{vals if vals else '0'}}};\n"


def _functions(load_model: str):
    """CasADi f, y and the dense Jacobian of [f; y] w.r.t. [x; FMU inputs], and the indices
    of the constants the equations depend on."""
    import casadi as ca

    m = model.compiled(load_model)
    rates, outs = model.equations(
        [m.x[i] for i in range(m.n_x)],
        [m.u[i] for i in range(m.u.shape[0])],
        [m.c[i] for i in range(m.c.shape[0])],
        model._casadi_ops(),
        load_model,
    )
    y = ca.vertcat(*[ca.SX(outs[k]) for k in output_names(load_model)])
    ode = ca.vertcat(*rates)
    known = ca.vertcat(m.x, *[m.u[k] for k in input_indices(load_model)])
    e = ca.vertcat(ode, y)
    f = ca.Function("lsp_f", [m.x, m.u, m.c], [ode])
    g = ca.Function("lsp_y", [m.x, m.u, m.c], [y])
    jac = ca.Function("lsp_jac", [m.x, m.u, m.c], [ca.densify(ca.jacobian(e, known))])
    used = [k for k in range(m.c.shape[0]) if ca.depends_on(e, m.c[k])]
    return (f, g, jac), used, int(y.shape[0])


def _source(load_model: str, fmi_version: str, x0, u0, c, identifier: str, guid: str) -> str:
    """The FMU's single C translation unit: CasADi code, build constants, FMI wrapper."""
    from importlib import resources

    import casadi as ca

    fns, used, ny = _functions(load_model)
    with tempfile.TemporaryDirectory(prefix="lspump-fmu-cg-") as tmp:
        cg = ca.CodeGenerator("lsp_model.c", {"with_header": False, "casadi_int": "long long"})
        for fn in fns:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        code = Path(tmp, "lsp_model.c").read_text()
    nx = x0.size
    uidx = input_indices(load_model)
    defines = (
        f"\n/* ---- lspump {__version__}: FMU build constants ---- */\n"
        f"#define LSP_NX {nx}\n#define LSP_NU {len(uidx)}\n#define LSP_NY {ny}\n"
        f"#define LSP_NUFULL {u0.size}\n"
        f"#define LSP_NC {c.size}\n#define LSP_NP {len(used)}\n"
        f'#define LSP_MODEL_ID "{identifier}"\n#define LSP_GUID "{guid}"\n'
        f"#define LSP_SZ_ARG {max(fn.sz_arg() for fn in fns)}\n"
        f"#define LSP_SZ_RES {max(fn.sz_res() for fn in fns)}\n"
        f"#define LSP_SZ_IW {max(fn.sz_iw() for fn in fns)}\n"
        f"#define LSP_SZ_W {max(fn.sz_w() for fn in fns)}\n"
        + _c_array("LSP_X0", x0)
        + _c_array("LSP_U0", u0)
        + _c_array("LSP_C0", c)
        + _c_array("LSP_NOMINAL", model.state_scale(load_model))
        + _c_array("LSP_UIDX", uidx, "int")
        + _c_array("LSP_PIDX", used, "int")
    )
    here = resources.files("lspump.export")
    wrapper = (here / "fmi_core.c").read_text() + (here / _WRAPPER[fmi_version]).read_text()
    return code + defines + wrapper


def _compile(src: str, out: Path, cc: str) -> None:
    with tempfile.TemporaryDirectory(prefix="lspump-fmu-build-") as tmp:
        c_file = Path(tmp, "model.c")
        c_file.write_text(src)
        lib = Path(tmp, out.name)
        r = subprocess.run(
            [cc, *_FLAGS, str(c_file), "-o", str(lib), "-lm"], capture_output=True, text=True
        )
        if r.returncode != 0:
            raise LspumpError(
                f"compiling the FMU with {cc} failed: {' '.join(r.stderr.split())[-400:]}"
            )
        shutil.copyfile(lib, out)


def build_fmu(
    params: Parameters | ParameterSet,
    path: str | os.PathLike,
    *,
    fmi_version: str = "2.0",
    start: str = "rest",
    stop_time: float = 2.0,
    model_identifier: str | None = None,
) -> FmuExport:
    """Build an FMI model-exchange FMU of the model with parameter set ``params``.

    Parameters
    ----------
    params : Parameters or ParameterSet
        The parameter set (its constants become the FMU's tunable parameters' start values).
    path : path-like
        The ``.fmu`` file to write (atomically: no partial file on failure).
    fmi_version : {"2.0", "3.0"}
        FMI standard version.
    start : {"rest", "equilibrium"}
        Start values of the states: the Ch. 4.1 rest state, or the operating point (trim).
    stop_time : float
        The ``DefaultExperiment`` stop time [s].
    model_identifier : str, optional
        C identifier and binary name (default: from the file name).

    Raises
    ------
    LspumpError
        Bad arguments, no C compiler, an unsupported platform, or a failed compile.
    """
    from ..io import atomic_write, check_output_path

    p, set_name = as_params(params, "build_fmu: params")
    fmi_version = choice(fmi_version, "fmi_version", FMI_VERSIONS)
    start = choice(start, "start", ("rest", "equilibrium"))
    stop_time = positive(stop_time, "stop_time", unit="s")
    path = check_output_path(path, (".fmu",), "FMU file")
    folder, suffix = platform_folder(fmi_version)
    cc = compiler()
    if cc is None:
        raise LspumpError("FMU export needs a C compiler: install gcc (or set CC)")
    if model_identifier is not None and not isinstance(model_identifier, str):
        raise LspumpTypeError(
            f"model_identifier must be a C identifier text, got {type(model_identifier).__name__}",
            argument="model_identifier",
            value=model_identifier,
        )
    ident = _identifier(model_identifier or path.stem)
    if model_identifier is not None and ident != model_identifier:
        raise LspumpError(
            f"model_identifier {model_identifier!r} is not a C identifier "
            f"(letters, digits, _; not starting with a digit)"
        )
    t0 = time.perf_counter()
    if start == "equilibrium":
        from ..solve.operating_point import trim

        x0 = np.asarray(trim(p).state, dtype=float)
    else:
        x0 = model.initial_state(p)
    u0 = model.default_inputs(p)
    c = model.constants(p)
    # GUID: a hash of everything that goes into the binary (same inputs: same GUID)
    probe = _source(p.model_key, fmi_version, x0, u0, c, ident, "{GUID}")
    guid = "{" + str(uuid.UUID(hashlib.sha256(probe.encode()).hexdigest()[:32])) + "}"
    src = probe.replace('#define LSP_GUID "{GUID}"', f'#define LSP_GUID "{guid}"')
    _, used, _ = _functions(p.model_key)
    vars_ = variables(p.model_key, x0, u0, c, used)
    name = set_name or "parameters"
    xml = model_description_xml(
        vars_,
        fmi_version=fmi_version,
        model_name=f"lspump {name}",
        model_identifier=ident,
        guid=guid,
        description=f"lspump {__version__}: load-sensing pump model "
        f"({_load_text(p)}), parameter set {name}, start {start}",
        generation_tool=f"lspump {__version__}",
        generation_time=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        stop_time=float(stop_time),
        source_file=f"{ident}.c",
    )
    with tempfile.TemporaryDirectory(prefix="lspump-fmu-") as tmp:
        lib = Path(tmp, ident + suffix)
        _compile(src, lib, cc)

        def write(tmp_path: str) -> None:
            with zipfile.ZipFile(tmp_path, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                z.write(lib, f"binaries/{folder}/{ident}{suffix}")
                z.writestr(f"sources/{ident}.c", src)
                if fmi_version == "3.0":
                    z.writestr("sources/buildDescription.xml", _build_description(ident))
                z.writestr("documentation/index.html", _documentation(vars_, name, ident))

        atomic_write(path, write)
    return FmuExport(
        path,
        fmi_version,
        ident,
        guid,
        name,
        start,
        p.model_key if p.system.is_thesis else "system",
        vars_,
        time.perf_counter() - t0,
        folder,
    )


def _load_text(p) -> str:
    """``motor load`` / ``testbed load`` for the thesis's circuits, else the components."""
    sysm = p.system
    if sysm.is_thesis:
        return f"{p.load_model} load"
    return "system: " + ", ".join(f"{c.name} ({c.type})" for c in sysm.components)


def _build_description(ident: str) -> str:
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
        f'  <BuildConfiguration modelIdentifier="{ident}">\n'
        f'    <SourceFileSet language="C99">\n      <SourceFile name="{ident}.c"/>\n'
        "    </SourceFileSet>\n  </BuildConfiguration>\n</fmiBuildDescription>\n"
    )


def _documentation(vars_: list[FmuVariable], name: str, ident: str) -> str:
    import html

    rows = "".join(
        f"<tr><td>{html.escape(v.name)}</td><td>{v.vr}</td><td>{v.causality}</td>"
        f"<td>{html.escape(v.unit or '')}</td><td>{'' if v.start is None else v.start:}"
        f"</td><td>{html.escape(v.description)}</td></tr>"
        for v in vars_
    )
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{ident}</title></head>"
        f"<body><h1>{ident}: lspump {html.escape(name)}</h1><p>Load-sensing pump model "
        "exported by lspump (Eqs. 4-22 of the thesis; docs/model.md). States are SI; the "
        "parameters are the model constants.</p><table border='1'><tr><th>name</th>"
        "<th>valueReference</th><th>causality</th><th>unit</th><th>start</th>"
        f"<th>description</th></tr>{rows}</table></body></html>"
    )
