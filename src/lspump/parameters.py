"""Parameter sets of the LS pump model, as frozen, validated, SI dataclasses.

Each built-in set is a TOML file under ``lspump/data`` with a ``[meta]`` table that cites its
source in the thesis (App. C, Table 2, Ch. 6) and ``NOTES.md``; every value carries its unit.
A set may name a ``base`` set and override some of its values (``thesis`` = ``appendix-c`` with
the reconciled load volume; the scenarios = ``thesis`` with one piston area scaled).

Derived quantities (x_null, C_i, C_p, piston and spool areas, the bias-spring pre-load y_p)
are computed here, never typed in. y_p is not listed anywhere in the thesis (NOTES.md item 4):
a set may declare ``[derive] y_p = { control_pressure = ... }`` and y_p is then solved so that
the model's regulating-branch equilibrium has that control pressure (App. B x2o = 1.1879 MPa).
A set that inherits from a base keeps the base's y_p (a spring is hardware: changing a piston
area in Ch. 6 does not re-tune the spring), unless it declares its own ``[derive]`` or ``y_p``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import tomllib

from .errors import LspumpError
from .units import canonical_unit, parse_quantity, to_si

_POS = "positive"
_NONNEG = "nonnegative"
_ANY = "any"


def _p(symbol: str, unit: str, description: str, check: str = _POS, default: float | None = None):
    meta = {"symbol": symbol, "unit": unit, "description": description, "check": check}
    if default is None:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Parameters:
    """All parameters of the 8-state LS pump model (Eqs. 4-22), in SI units.

    Field metadata holds the unit, the thesis symbol and a description (``Parameters.to_records``).
    Instances are immutable and picklable; use :meth:`replace` or :meth:`with_overrides` to
    change values (both re-validate).

    Notes
    -----
    Actuator areas follow NOTES.md item 1: the area multiplying x1 (discharge pressure) in
    Eqs. 4, 16 and 21 is the *bias* actuator (``d_bias`` = 0.01398 m), the one multiplying x2
    (control pressure) in Eqs. 8, 16 and 21 is the *control* actuator (``d_control``). The
    thesis's nomenclature names them A_1/A_2 the other way round; the equations are what count.
    """

    # --- PDFCV (pump displacement flow control valve), Eqs. 9, 12-15
    d: float = _p("d", "m", "PDFCV spool diameter")
    k_spool: float = _p("k_spool", "N/m", "PDFCV spring rate")
    m_spool: float = _p("m_spool", "kg", "PDFCV spool mass")
    K_SV: float = _p("K_SV", "N s/m", "PDFCV viscous damping gain", _NONNEG)
    x_p: float = _p("x_p", "m", "PDFCV spring pre-load compression", _ANY)
    K_SVA: float = _p("K_SVA", "m^2", "PDFCV circumferential leakage area (control to tank)", _NONNEG)
    margin: float = _p("Δp_margin", "Pa", "desired margin pressure (sets x_null)")
    # --- swash plate / actuators, Eqs. 7, 16-21
    d_bias: float = _p("A_1 (Eqs. 4,16,21)", "m", "bias actuator piston diameter (acted on by x1)")
    d_control: float = _p("A_2 (Eqs. 8,16,21)", "m", "control actuator piston diameter (acted on by x2)")
    area_factor_bias: float = _p("-", "-", "scale on the bias piston area (Ch. 6 scenario 3: 0.5)")
    area_factor_control: float = _p("-", "-", "scale on the control piston area (Ch. 6 scenario 2: 0.34)")
    k_1: float = _p("k_1", "N/m", "bias actuator spring rate")
    y_p: float = _p("y_p", "m", "bias spring pre-load distance (derived, NOTES.md item 4)", _ANY)
    m_1: float = _p("m_1", "kg", "bias actuator piston mass")
    m_2: float = _p("m_2", "kg", "control actuator piston mass")
    K_AG: float = _p("K_AG", "N s/m", "actuator viscous damping gain", _NONNEG)
    L: float = _p("L", "m", "actuator moment arm about the swash-plate pivot")
    y_max: float = _p("y_max", "m", "maximum actuator displacement (stop at x6 = y_max: zero angle)")
    alpha_max: float = _p("α_max", "rad", "maximum swash-plate angle (normalises Eq. 5)")
    # --- pump, Eqs. 5, 17-19
    N: float = _p("N", "-", "number of pistons")
    A_p: float = _p("A_p", "m^2", "area of one piston")
    r: float = _p("r", "m", "piston pitch radius")
    M_p: float = _p("M_p", "kg", "mass of one piston-slipper assembly")
    gamma: float = _p("γ", "rad", "pressure carry-over angle", _NONNEG)
    V_d: float = _p("V_d", "m^3/rad", "pump volumetric displacement")
    omega_p: float = _p("ω_p", "rad/s", "pump shaft speed")
    # --- fluid and orifices, Eqs. 2-3, 6, 13
    beta: float = _p("β", "Pa", "fluid bulk modulus")
    rho: float = _p("ρ", "kg/m^3", "fluid density")
    C_d: float = _p("C_d", "-", "discharge coefficient")
    C_c: float = _p("C_c", "-", "contraction coefficient")
    theta: float = _p("θ", "rad", "jet angle for flow forces", _ANY)
    A_o: float = _p("A_o", "m^2", "flow control valve (FCV) orifice area", _NONNEG)
    # --- volumes, Eqs. 4, 8, 10
    V_pd: float = _p("V_pd", "m^3", "pump discharge volume")
    V_c: float = _p("V_c", "m^3", "control actuator volume")
    V_L: float = _p("V_L", "m^3", "load pressure volume")
    # --- motor load, Eqs. 10, 22
    V_m: float = _p("V_m", "m^3/rad", "motor volumetric displacement")
    b_m: float = _p("b_m", "N m s", "motor load viscous damping gain", _NONNEG)
    J_m: float = _p("J_m", "kg m^2", "motor load moment of inertia")
    # --- values the thesis does not give (NOTES.md item 10): documented defaults
    P_tank: float = _p("P_Tank", "Pa", "tank pressure (gauge; the thesis uses 0)", _ANY, 0.0)
    dp_laminar: float = _p(
        "-", "Pa", "orifice laminar-transition pressure drop (sqrt regularisation)", _POS, 1.0e4
    )
    p_floor_band: float = _p(
        "-", "Pa", "band below P_Tank in which a falling pressure is stopped", _POS, 1.0e4
    )
    spool_travel: float = _p(
        "-", "m", "PDFCV travel either side of x_null before its stop", _POS, 1.0e-3
    )
    k_stop_spool: float = _p("-", "N/m", "PDFCV end-stop contact stiffness (penalty)", _POS, 1.0e7)
    k_stop_actuator: float = _p(
        "-", "N/m", "actuator end-stop contact stiffness (penalty)", _POS, 1.0e8
    )
    zeta_stop: float = _p("-", "-", "end-stop contact damping ratio (1 = critical)", _NONNEG, 1.0)
    # --- optional margin droop (Ch. 4.1: 2.9 MPa falling to 2.6 MPa above ~13 MPa)
    ls_droop: float = _p(
        "-", "-", "LS-line sensed-pressure loss per Pa of load above the knee (0 = none)",
        _NONNEG, 0.0)
    ls_droop_knee: float = _p("-", "Pa", "load pressure where the margin droop starts", _NONNEG,
                              13e6)
    ls_droop_width: float = _p("-", "Pa", "smoothing width of the droop knee (softplus)", _POS,
                               5e5)
    # --- model variant
    load_model: str = field(
        default="motor",
        metadata={
            "symbol": "-",
            "unit": "",
            "description": "load: 'motor' (8 states, App. C) or 'testbed' (6 states, Ch. 4.1)",
            "check": "choice",
        },
    )

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            check = f.metadata["check"]
            if check == "choice":
                if v not in ("motor", "testbed"):
                    raise LspumpError(
                        f"parameter load_model: {v!r} is not valid; use 'motor' or 'testbed'"
                    )
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise LspumpError(f"parameter {f.name}: {v!r} is not a number")
            if not math.isfinite(v):
                raise LspumpError(f"parameter {f.name} ({f.metadata['description']}) is {v}")
            unit = f.metadata["unit"] or "-"
            if check == _POS and not v > 0:
                raise LspumpError(
                    f"parameter {f.name} ({f.metadata['description']}) must be > 0 {unit}, got {v}"
                )
            if check == _NONNEG and v < 0:
                raise LspumpError(
                    f"parameter {f.name} ({f.metadata['description']}) must be >= 0 {unit}, got {v}"
                )
        if self.N < 1:
            raise LspumpError(f"parameter N (number of pistons) must be >= 1, got {self.N}")
        if self.ls_droop >= 1:
            raise LspumpError(f"parameter ls_droop must be in [0, 1), got {self.ls_droop}")
        if not 0 < self.C_d <= 1 or not 0 < self.C_c <= 1:
            raise LspumpError("parameters C_d and C_c must lie in (0, 1]")

    # ------------------------------------------------------------------ derived quantities
    @property
    def A_A(self) -> float:
        """PDFCV cross-sectional area A_A = π d² / 4 (Eq. 12) [m²]."""
        return math.pi * self.d**2 / 4

    @property
    def A_bias(self) -> float:
        """Bias piston area (multiplies x1 in Eqs. 4, 16, 21) [m²]."""
        return self.area_factor_bias * math.pi * self.d_bias**2 / 4

    @property
    def A_control(self) -> float:
        """Control piston area (multiplies x2 in Eqs. 8, 16, 21) [m²]."""
        return self.area_factor_control * math.pi * self.d_control**2 / 4

    @property
    def x_null(self) -> float:
        """Spool null position x_null = Δp_margin A_A / k_spool − x_p (NOTES.md item 2) [m]."""
        return self.margin * self.A_A / self.k_spool - self.x_p

    @property
    def x4_min(self) -> float:
        """Lower PDFCV stop: x_null − spool_travel [m] (thesis silent, NOTES.md item 10)."""
        return self.x_null - self.spool_travel

    @property
    def x4_max(self) -> float:
        """Upper PDFCV stop: x_null + spool_travel [m]."""
        return self.x_null + self.spool_travel

    @property
    def C_i(self) -> float:
        """Swivel-torque inertia coefficient C_i = N M_p r² ω² / 2 (Eq. 18) [N m/rad]."""
        return self.N * self.M_p * self.r**2 * self.omega_p**2 / 2

    @property
    def C_p(self) -> float:
        """Swivel-torque pressure coefficient C_p = N A_p r γ / (2π) (Eq. 19) [m³]."""
        return self.N * self.A_p * self.r * self.gamma / (2 * math.pi)

    @property
    def K_ff(self) -> float:
        """Static flow-force gain 2 C_d² π d cos θ / C_c (Eq. 13) [m]: F_f = −K_ff·opening·Δp."""
        return 2 * self.C_d**2 * math.pi * self.d * math.cos(self.theta) / self.C_c

    @property
    def n_states(self) -> int:
        """8 for the motor load (Eq. 1), 6 for the test-bed mode (x3 an input, no x8)."""
        return 8 if self.load_model == "motor" else 6

    # ------------------------------------------------------------------ changing values
    def replace(self, **changes: Any) -> "Parameters":
        """Return a copy with SI values changed; unknown keys fail with the closest names."""
        for k in changes:
            check_key(k)
        return dataclasses.replace(self, **changes)

    def with_overrides(self, overrides: Mapping[str, Any] | None) -> "Parameters":
        """Return a copy with overrides applied; values may be numbers (SI) or strings with a unit.

        >>> thesis().with_overrides({"margin": "21bar", "omega_p": "1500rpm"})  # doctest: +SKIP
        """
        if not overrides:
            return self
        changes: dict[str, Any] = {}
        for k, v in overrides.items():
            f = check_key(k)
            if f.metadata["check"] == "choice":
                changes[k] = str(v)
            elif isinstance(v, str):
                changes[k] = parse_quantity(v, f.metadata["unit"] or None, what=f"parameter {k}")
            else:
                changes[k] = float(v)
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ introspection
    def to_records(self) -> list[dict[str, Any]]:
        """``[{"key", "value", "unit", "symbol", "description"}]``, values in SI (CLI contract)."""
        out = []
        for f in dataclasses.fields(self):
            out.append({"key": f.name, "value": getattr(self, f.name), "unit": f.metadata["unit"],
                        "symbol": f.metadata["symbol"], "description": f.metadata["description"]})
        return out

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


_FIELDS = {f.name: f for f in dataclasses.fields(Parameters)}


def check_key(key: str) -> dataclasses.Field:
    """Return the field for ``key`` or raise an error that suggests the closest valid names."""
    if key in _FIELDS:
        return _FIELDS[key]
    lower = {k.lower(): k for k in _FIELDS}
    close = [lower[k] for k in difflib.get_close_matches(key.lower(), list(lower), n=3, cutoff=0.5)]
    for k in difflib.get_close_matches(key, list(_FIELDS), n=3, cutoff=0.5):
        if k not in close:
            close.append(k)
    close = close[:3]
    hint = f"; did you mean {', '.join(close)}?" if close else "; see 'lspump params show'"
    raise LspumpError(f"unknown parameter {key!r}{hint}")


# ---------------------------------------------------------------------- parameter-set files
@dataclass(frozen=True)
class ParameterSet:
    """A named, cited parameter set: the validated :class:`Parameters` and its ``[meta]``."""

    name: str
    params: Parameters
    meta: Mapping[str, Any]
    sources: Mapping[str, str]  # per-key citation


def _data_dir():
    return resources.files("lspump") / "data"


def list_sets() -> list[str]:
    """Names of the built-in parameter sets."""
    return sorted(p.name[:-5] for p in _data_dir().iterdir() if p.name.endswith(".toml"))


def _read_toml(name_or_path: str | Path) -> tuple[dict, str]:
    p = Path(str(name_or_path))
    if p.suffix == ".toml" and p.exists():
        try:
            return tomllib.loads(p.read_text()), str(p)
        except tomllib.TOMLDecodeError as e:
            raise LspumpError(f"parameter file {p}: {e}") from None
    res = _data_dir() / f"{name_or_path}.toml"
    if not res.is_file():
        close = difflib.get_close_matches(str(name_or_path), list_sets(), n=3, cutoff=0.4)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise LspumpError(
            f"unknown parameter set {str(name_or_path)!r} (not a built-in set nor a .toml file)"
            f"{hint}; built-in sets: {', '.join(list_sets())}"
        )
    return tomllib.loads(res.read_text()), f"lspump/data/{name_or_path}.toml"


def _value_si(key: str, entry: Any, where: str) -> Any:
    f = check_key(key)
    if f.metadata["check"] == "choice":
        return str(entry["value"] if isinstance(entry, dict) else entry)
    if isinstance(entry, dict):
        if "value" not in entry:
            raise LspumpError(f"{where}: parameter {key} has no 'value'")
        unit = entry.get("unit", f.metadata["unit"])
        try:
            canonical_unit(unit)
        except LspumpError as e:
            raise LspumpError(f"{where}: parameter {key}: {e}") from None
        return to_si(entry["value"], unit, f.metadata["unit"] or "-", what=f"{where}: parameter {key}")
    if isinstance(entry, str):
        return parse_quantity(entry, f.metadata["unit"] or None, what=f"{where}: parameter {key}")
    return float(entry)


def load_set(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> ParameterSet:
    """Load a built-in set by name, or a TOML file by path, and apply ``overrides``.

    Overrides are applied after y_p has been derived (a user changing the FCV area does not
    re-tune the bias spring); override ``y_p`` itself to change it.
    """
    doc, where = _read_toml(name_or_path)
    meta = dict(doc.get("meta", {}))
    unknown_tables = set(doc) - {"meta", "parameters", "derive"}
    if unknown_tables:
        raise LspumpError(f"{where}: unknown table(s) {sorted(unknown_tables)}; "
                          "use [meta], [parameters], [derive]")
    values: dict[str, Any] = {}
    sources: dict[str, str] = {}
    base = meta.get("base")
    if base:
        parent = load_set(base)
        values.update(parent.params.to_dict())
        sources.update(parent.sources)
    for key, entry in doc.get("parameters", {}).items():
        try:
            values[key] = _value_si(key, entry, where)
        except LspumpError as e:
            msg = str(e)
            raise LspumpError(msg if msg.startswith(where) else f"{where}: {msg}") from None
        src = entry.get("source") if isinstance(entry, dict) else None
        sources[key] = src or meta.get("source", where)
    derive = doc.get("derive", {})
    if "y_p" in derive:
        values.setdefault("y_p", 0.0)
    missing = [f for f in _FIELDS if f not in values and _FIELDS[f].default is dataclasses.MISSING]
    if missing:
        raise LspumpError(f"{where}: missing parameter(s) {', '.join(missing)}")
    try:
        params = Parameters(**values)
    except TypeError as e:  # pragma: no cover - guarded by check_key
        raise LspumpError(f"{where}: {e}") from None
    except LspumpError as e:
        raise LspumpError(f"{where}: {e}") from None
    if "y_p" in derive:
        spec = derive["y_p"]
        if "control_pressure" not in spec:
            raise LspumpError(f"{where}: [derive] y_p needs 'control_pressure'")
        x2 = to_si(spec["control_pressure"], spec.get("unit", "Pa"), "Pa", what=f"{where}: derive y_p")
        from .operating_point import derive_y_p

        params = params.replace(y_p=derive_y_p(params, x2))
        sources["y_p"] = spec.get("source", "derived")
    if meta.get("load_model"):
        params = params.replace(load_model=str(meta["load_model"]))
    params = params.with_overrides(overrides)
    name = meta.get("name", str(name_or_path))
    return ParameterSet(name=name, params=params, meta=meta, sources=sources)


def load(name_or_path: str | Path = "thesis", overrides: Mapping[str, Any] | None = None) -> Parameters:
    """Shorthand: the :class:`Parameters` of :func:`load_set`."""
    return load_set(name_or_path, overrides).params


def thesis() -> Parameters:
    """The default set: App. C reconciled per NOTES.md so that it reproduces the thesis."""
    return load("thesis")


def parse_assignments(items: list[str] | None) -> dict[str, str]:
    """Parse CLI ``KEY=VALUE`` strings (values keep their unit text for :meth:`with_overrides`)."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise LspumpError(f"--set {item!r}: expected KEY=VALUE, e.g. --set margin=21bar")
        k, v = item.split("=", 1)
        k, v = k.strip(), v.strip()
        check_key(k)
        if v == "":
            raise LspumpError(f"--set {item!r}: empty value for {k}")
        out[k] = v
    return out
