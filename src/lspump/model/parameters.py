"""Parameters of the LS pump model: a frozen, validated, picklable SI dataclass.

Every field carries its thesis symbol, SI unit, description and two ranges:

* a **physical range**: outside it a value is meaningless for any hydraulic pump (a bulk
  modulus of 1e300 Pa, a spool of 1e-300 kg, a pump at 1e9 rad/s) and is rejected with an
  :class:`~lspump.errors.LspumpError` that names the parameter, its unit and the range;
* a **typical range** of LS pumps and their oils (from the thesis's App. C and Table 2 and
  from catalogue values of axial-piston pumps): a value outside it is accepted but reported by
  :meth:`Parameters.atypical` (and as a :class:`~lspump.errors.ParameterRangeWarning` when a
  user loads or overrides it), because a researcher may want it on purpose.

Integer quantities (the number of pistons) must be whole numbers. The parameter-set files are
read by :mod:`lspump.model.sets`.

Optional model extensions (the thesis's Ch. 8 future work; docs/future-work.md), each off by
default so that the thesis's model is unchanged: pump leakage ``leak_discharge`` and
``leak_control`` [m³/(s Pa)], transient flow-force damping lengths ``damping_length_supply`` and
``damping_length_tank`` [m], the orifice laminar-turbulent transition ``Re_critical`` [-] with the
oil's kinematic viscosity ``nu`` [m²/s], and the PDFCV overlap ``spool_overlap`` [m].

Actuator areas follow docs/reconciliations.md R1: the area multiplying x1 (discharge pressure)
in Eqs. 4, 16 and 21 is the *bias* actuator (``d_bias`` = 0.01398 m), the one multiplying x2
(control pressure) in Eqs. 8, 16 and 21 is the *control* actuator (``d_control``). The thesis's
nomenclature names them A_1/A_2 the other way round; the equations are what count.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .._check import is_integer, is_real
from ..errors import LspumpError, LspumpTypeError
from ..units import parse_quantity

__all__ = ["Parameters", "LOAD_MODELS", "check_key", "parameter_info"]

LOAD_MODELS = ("motor", "testbed")
_PI = math.pi


@dataclass(frozen=True)
class _Range:
    lo: float
    hi: float
    lo_open: bool = False  # lo itself excluded (a strictly positive quantity)

    def contains(self, v: float) -> bool:
        return (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi

    def text(self, unit: str) -> str:
        u = f" {unit}" if unit and unit != "-" else ""
        if self.lo_open and self.lo == 0:
            return f"> 0 and <= {self.hi:g}{u}"
        return f"{self.lo:g} .. {self.hi:g}{u}"


def _p(
    symbol: str,
    unit: str,
    description: str,
    physical: tuple,
    typical: tuple,
    default: float | None = None,
    integer: bool = False,
    lo_open: bool = True,
):
    """A field with its metadata. ``physical``/``typical``: ``(lo, hi)``; ``lo_open``: the
    lower physical bound is excluded (strictly positive quantities)."""
    meta = {
        "symbol": symbol,
        "unit": unit,
        "description": description,
        "physical": _Range(physical[0], physical[1], lo_open),
        "typical": _Range(typical[0], typical[1]),
        "integer": integer,
        "check": "number",
    }
    if default is None:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Parameters:
    """All parameters of the 8-state LS pump model (Eqs. 4-22), in SI units.

    Field metadata holds the unit, the thesis symbol, a description and the physical and
    typical ranges (:func:`parameter_info`). Instances are immutable and picklable; use
    :meth:`replace` or :meth:`with_overrides` to change values (both re-validate).
    """

    # --- PDFCV (pump displacement flow control valve), Eqs. 9, 12-15
    d: float = _p("d", "m", "PDFCV spool diameter", (1e-4, 0.2), (2e-3, 0.03))
    k_spool: float = _p("k_spool", "N/m", "PDFCV spring rate", (1.0, 1e9), (1e3, 1e6))
    m_spool: float = _p("m_spool", "kg", "PDFCV spool mass", (1e-5, 10.0), (1e-3, 0.1))
    K_SV: float = _p(
        "K_SV", "N s/m", "PDFCV viscous damping gain", (0.0, 1e6), (0.0, 1e3), lo_open=False
    )
    x_p: float = _p(
        "x_p", "m", "PDFCV spring pre-load compression", (-0.5, 0.5), (-0.05, 0.05), lo_open=False
    )
    K_SVA: float = _p(
        "K_SVA",
        "m^2",
        "PDFCV circumferential leakage area (control to tank)",
        (0.0, 1e-2),
        (0.0, 1e-4),
        lo_open=False,
    )
    margin: float = _p(
        "Δp_margin", "Pa", "desired margin pressure (sets x_null)", (1e4, 5e7), (5e5, 5e6)
    )
    # --- swash plate / actuators, Eqs. 7, 16-21
    d_bias: float = _p(
        "A_1 (Eqs. 4,16,21)",
        "m",
        "bias actuator piston diameter (acted on by x1)",
        (1e-4, 1.0),
        (3e-3, 0.1),
    )
    d_control: float = _p(
        "A_2 (Eqs. 8,16,21)",
        "m",
        "control actuator piston diameter (acted on by x2)",
        (1e-4, 1.0),
        (3e-3, 0.1),
    )
    area_factor_bias: float = _p(
        "-",
        "-",
        "scale on the bias piston area (Ch. 6 scenario 3: 0.5)",
        (1e-3, 100.0),
        (0.1, 10.0),
    )
    area_factor_control: float = _p(
        "-",
        "-",
        "scale on the control piston area (Ch. 6 scenario 2: 0.34)",
        (1e-3, 100.0),
        (0.1, 10.0),
    )
    k_1: float = _p("k_1", "N/m", "bias actuator spring rate", (1.0, 1e9), (1e2, 1e6))
    y_p: float = _p(
        "y_p",
        "m",
        "bias spring pre-load distance (derived, docs/reconciliations.md R4)",
        (-1.0, 1.0),
        (-0.1, 0.2),
        lo_open=False,
    )
    m_1: float = _p("m_1", "kg", "bias actuator piston mass", (1e-4, 100.0), (0.01, 10.0))
    m_2: float = _p("m_2", "kg", "control actuator piston mass", (1e-4, 100.0), (0.01, 10.0))
    K_AG: float = _p(
        "K_AG", "N s/m", "actuator viscous damping gain", (0.0, 1e7), (0.0, 1e4), lo_open=False
    )
    L: float = _p(
        "L", "m", "actuator moment arm about the swash-plate pivot", (1e-3, 5.0), (0.01, 0.5)
    )
    y_max: float = _p(
        "y_max",
        "m",
        "maximum actuator displacement (stop at x6 = y_max: zero angle)",
        (1e-4, 1.0),
        (1e-3, 0.1),
    )
    alpha_max: float = _p(
        "α_max", "rad", "maximum swash-plate angle (normalises Eq. 5)", (0.01, 1.2), (0.05, 0.45)
    )
    # --- pump, Eqs. 5, 17-19
    N: float = _p("N", "-", "number of pistons", (1, 40), (5, 13), integer=True, lo_open=False)
    A_p: float = _p("A_p", "m^2", "area of one piston", (1e-7, 0.05), (1e-5, 5e-3))
    r: float = _p("r", "m", "piston pitch radius", (1e-3, 1.0), (0.01, 0.2))
    M_p: float = _p("M_p", "kg", "mass of one piston-slipper assembly", (1e-4, 10.0), (5e-3, 1.0))
    gamma: float = _p(
        "γ", "rad", "pressure carry-over angle", (0.0, _PI / 2), (0.0, 0.6), lo_open=False
    )
    V_d: float = _p("V_d", "m^3/rad", "pump volumetric displacement", (1e-9, 1e-2), (1e-7, 2e-4))
    omega_p: float = _p("ω_p", "rad/s", "pump shaft speed", (0.1, 2000.0), (10.0, 400.0))
    # --- fluid and orifices, Eqs. 2-3, 6, 13
    beta: float = _p("β", "Pa", "fluid bulk modulus", (1e6, 1e11), (1e8, 3e9))
    rho: float = _p("ρ", "kg/m^3", "fluid density", (100.0, 2e4), (700.0, 1100.0))
    C_d: float = _p("C_d", "-", "discharge coefficient", (0.0, 1.0), (0.5, 0.9))
    C_c: float = _p("C_c", "-", "contraction coefficient", (0.0, 1.0), (0.5, 1.0))
    theta: float = _p(
        "θ", "rad", "jet angle for flow forces", (-_PI, _PI), (0.3, 1.5), lo_open=False
    )
    A_o: float = _p(
        "A_o",
        "m^2",
        "flow control valve (FCV) orifice area",
        (0.0, 0.1),
        (0.0, 1e-3),
        lo_open=False,
    )
    # --- volumes, Eqs. 4, 8, 10
    V_pd: float = _p("V_pd", "m^3", "pump discharge volume", (1e-8, 10.0), (1e-5, 0.05))
    V_c: float = _p("V_c", "m^3", "control actuator volume", (1e-9, 1.0), (1e-6, 0.01))
    V_L: float = _p("V_L", "m^3", "load pressure volume", (1e-8, 10.0), (1e-5, 0.05))
    # --- motor load, Eqs. 10, 22
    V_m: float = _p("V_m", "m^3/rad", "motor volumetric displacement", (1e-9, 0.1), (1e-7, 1e-3))
    b_m: float = _p(
        "b_m", "N m s", "motor load viscous damping gain", (0.0, 1e6), (0.0, 1e3), lo_open=False
    )
    J_m: float = _p("J_m", "kg m^2", "motor load moment of inertia", (1e-6, 1e5), (1e-3, 100.0))
    # --- values the thesis does not give (docs/reconciliations.md R10): documented defaults
    P_tank: float = _p(
        "P_Tank",
        "Pa",
        "tank pressure (gauge; the thesis uses 0)",
        (-1e5, 5e6),
        (0.0, 5e5),
        0.0,
        lo_open=False,
    )
    dp_laminar: float = _p(
        "-",
        "Pa",
        "orifice laminar-transition pressure drop (sqrt regularisation)",
        (1.0, 1e6),
        (1e2, 1e5),
        1.0e4,
    )
    p_floor_band: float = _p(
        "-",
        "Pa",
        "band below P_tank in which a falling pressure is stopped",
        (1.0, 1e6),
        (1e2, 1e5),
        1.0e4,
    )
    spool_travel: float = _p(
        "-",
        "m",
        "PDFCV travel either side of x_null before its stop",
        (1e-6, 0.1),
        (1e-4, 1e-2),
        1.0e-3,
    )
    k_stop_spool: float = _p(
        "-", "N/m", "PDFCV end-stop contact stiffness (penalty)", (1e3, 1e12), (1e5, 1e9), 1.0e7
    )
    k_stop_actuator: float = _p(
        "-", "N/m", "actuator end-stop contact stiffness (penalty)", (1e3, 1e12), (1e5, 1e10), 1.0e8
    )
    zeta_stop: float = _p(
        "-",
        "-",
        "end-stop contact damping ratio (1 = critical)",
        (0.0, 100.0),
        (0.0, 2.0),
        1.0,
        lo_open=False,
    )
    # --- optional margin droop (Ch. 4.1: 2.9 MPa falling to 2.6 MPa above ~13 MPa)
    ls_droop: float = _p(
        "-",
        "-",
        "LS-line sensed-pressure loss per Pa of load above the knee (0 = none)",
        (0.0, 0.999),
        (0.0, 0.3),
        0.0,
        lo_open=False,
    )
    ls_droop_knee: float = _p(
        "-",
        "Pa",
        "load pressure where the margin droop starts",
        (0.0, 1e8),
        (0.0, 4e7),
        13e6,
        lo_open=False,
    )
    ls_droop_width: float = _p(
        "-", "Pa", "smoothing width of the droop knee (softplus)", (1.0, 1e8), (1e3, 5e6), 5e5
    )
    # --- optional model extensions (Ch. 8 future work; lspump extensions, each off by default
    # so that the thesis's model is unchanged; docs/future-work.md)
    leak_discharge: float = _p(
        "-",
        "m^3/s/Pa",
        "laminar pump leakage conductance, discharge volume to case (0 = none)",
        (0.0, 1e-8),
        (0.0, 1e-11),
        0.0,
        lo_open=False,
    )
    leak_control: float = _p(
        "-",
        "m^3/s/Pa",
        "laminar leakage conductance, control chamber to case (0 = none)",
        (0.0, 1e-8),
        (0.0, 1e-11),
        0.0,
        lo_open=False,
    )
    damping_length_supply: float = _p(
        "L_s",
        "m",
        "transient flow-force damping length of the "
        "PDFCV supply edge (> 0 damps, < 0 destabilises; 0 = none)",
        (-0.1, 0.1),
        (-0.03, 0.03),
        0.0,
        lo_open=False,
    )
    damping_length_tank: float = _p(
        "L_t",
        "m",
        "transient flow-force damping length of the "
        "PDFCV tank edge (> 0 damps, < 0 destabilises; 0 = none)",
        (-0.1, 0.1),
        (-0.03, 0.03),
        0.0,
        lo_open=False,
    )
    Re_critical: float = _p(
        "Re_cr",
        "-",
        "critical Reynolds number of the orifices' laminar-"
        "turbulent transition (0 = fixed dp_laminar band instead)",
        (0.0, 1e5),
        (0.0, 3000.0),
        0.0,
        lo_open=False,
    )
    nu: float = _p(
        "ν",
        "m^2/s",
        "kinematic viscosity of the oil (used when Re_critical > 0)",
        (1e-8, 0.1),
        (5e-6, 5e-4),
        3.2e-5,
    )
    spool_overlap: float = _p(
        "-",
        "m",
        "PDFCV overlap: each metering edge opens only beyond "
        "this distance from x_null (dead-zone half-width; 0 = critical "
        "centre)",
        (0.0, 0.01),
        (0.0, 5e-4),
        0.0,
        lo_open=False,
    )
    # --- model variant
    load_model: str = field(
        default="motor",
        metadata={
            "symbol": "-",
            "unit": "",
            "check": "choice",
            "description": "load: 'motor' (8 states, App. C) or 'testbed' (6 states, Ch. 4.1); "
            "'system' when a circuit of components is given",
        },
    )
    #: The LS system's components and their values (:class:`~lspump.model.system.Circuit`):
    #: ``None`` is the set's own thesis circuit (``load_model``). A system file sets it.
    circuit: Any = field(
        default=None,
        compare=True,
        metadata={
            "symbol": "-",
            "unit": "",
            "check": "circuit",
            "description": "the system's components (a system file); none: the thesis's circuit",
        },
    )

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            md = f.metadata
            if md["check"] == "circuit":
                self._check_circuit()
                continue
            if md["check"] == "choice":
                if v == "system" and self.circuit is not None:
                    continue
                if v not in LOAD_MODELS:
                    raise LspumpError(
                        f"parameter load_model: {v!r} is not valid; use 'motor' or 'testbed'",
                        argument=f.name,
                        value=v,
                        valid=", ".join(LOAD_MODELS),
                    )
                continue
            unit = md["unit"] or "-"
            where = {"argument": f.name, "value": v, "valid": md["physical"].text(unit)}
            if not is_real(v):
                raise LspumpError(
                    f"parameter {f.name} ({md['description']}): {v!r} is not a number", **where
                )
            v = int(v) if is_integer(v) else float(v)
            if not math.isfinite(v):
                raise LspumpError(
                    f"parameter {f.name} ({md['description']}) is {v}; expected a "
                    f"finite number in {md['physical'].text(unit)}",
                    **where,
                )
            if md["integer"] and v != int(v):
                raise LspumpError(
                    f"parameter {f.name} ({md['description']}) must be a whole number, got {v}",
                    **where,
                )
            if not md["physical"].contains(v):
                rng = md["physical"]
                if rng.lo_open and rng.lo >= 0 and v <= 0:
                    raise LspumpError(
                        f"parameter {f.name} ({md['description']}) must be > 0 {unit}, got {v}",
                        **where,
                    )
                if rng.lo == 0 and not rng.lo_open and v < 0:
                    raise LspumpError(
                        f"parameter {f.name} ({md['description']}) must be >= 0 {unit}, got {v}",
                        **where,
                    )
                raise LspumpError(
                    f"parameter {f.name} ({md['description']}) = {v:g} {unit} is "
                    f"outside the physical range {rng.text(unit)}",
                    **where,
                )
            object.__setattr__(self, f.name, float(v))
        if self.spool_overlap >= self.spool_travel:
            raise LspumpError(
                f"parameter spool_overlap (PDFCV overlap) = {self.spool_overlap:g} m "
                f"must be smaller than spool_travel = {self.spool_travel:g} m: the "
                "valve would never open before its stop"
            )

    def _check_circuit(self) -> None:
        from .system import Circuit

        c = self.circuit
        if c is None:
            if self.load_model == "system":
                raise LspumpError(
                    "parameter load_model: 'system' needs a circuit (a system file)",
                    argument="load_model",
                    value="system",
                    valid=", ".join(LOAD_MODELS),
                )
            return
        if isinstance(c, Mapping):
            c = Circuit.from_dict(c)
        if not isinstance(c, Circuit):
            raise LspumpTypeError(
                f"parameter circuit: expected a Circuit (a system file), got {type(c).__name__}",
                argument="circuit",
            )
        c = c.completed()  # wiring, missing and unknown keys, defaults, value checks
        object.__setattr__(self, "circuit", c)
        object.__setattr__(self, "load_model", "system")

    @property
    def model_key(self) -> Any:
        """The key of the compiled model: ``load_model`` (``"motor"``, ``"testbed"``) for the
        thesis's circuits, the circuit's structure otherwise."""
        return self.load_model if self.circuit is None else self.circuit.structure

    @property
    def system(self):
        """The :class:`~lspump.model.system.System` of this set (its states, inputs, surfaces)."""
        from .system import system_for

        return system_for(self.model_key)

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
        """Spool null position x_null = Δp_margin A_A / k_spool − x_p (reconciliation R2) [m]."""
        return self.margin * self.A_A / self.k_spool - self.x_p

    @property
    def x4_min(self) -> float:
        """Lower PDFCV stop: x_null − spool_travel [m] (thesis silent, reconciliation R10)."""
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
        """8 for the motor load (Eq. 1), 6 for the test-bed mode (x3 an input, no x8), the
        system's count for a circuit."""
        if self.circuit is None:
            return 8 if self.load_model == "motor" else 6
        return self.system.n_x

    # ------------------------------------------------------------------ changing values
    def replace(self, **changes: Any) -> "Parameters":
        """Return a copy with SI values changed; unknown keys fail with the closest names.

        Parameters
        ----------
        **changes
            ``key=value`` pairs, values in SI [unit of each key] (re-validated).
        """
        own = {k: v for k, v in changes.items() if "." in k}
        for k in changes:
            if "." not in k:
                check_key(k)
        changes = {k: v for k, v in changes.items() if "." not in k}
        if own:
            changes["circuit"] = self._circuit_with(own)
        return dataclasses.replace(self, **changes)

    def _circuit_with(self, own: Mapping[str, Any]):
        """The circuit with ``{COMPONENT.KEY: value}`` changed (numbers SI or texts with a unit)."""
        if self.circuit is None:
            key = next(iter(own))
            raise LspumpError(
                f"{key}: this parameter set has no components (it is the thesis's "
                f"{self.load_model} circuit); give a system file (--system FILE.toml) with "
                f"a [{key.partition('.')[0]}] component",
                argument=key,
            )
        return self.circuit.with_values({k: self.component_value(k, v) for k, v in own.items()})

    def component_value(self, key: str, value: Any) -> float:
        """The SI value of a component parameter ``COMPONENT.KEY`` from a number or a text
        with a unit (``"0.8 mm"``).

        Parameters
        ----------
        key : str
            ``COMPONENT.KEY``.
        value : float or str
            A number [SI unit of the key] or a text with a unit.
        """
        if isinstance(value, str) and self.circuit is not None:
            comp, _, k = key.partition(".")
            unit = None
            if comp in self.circuit.names():
                for ps in self.system.component(comp).parameters:
                    if ps.key == k:
                        unit = ps.unit if ps.unit != "-" else None
            return parse_quantity(value, unit, what=f"parameter {key}")
        return value

    def with_overrides(self, overrides: Mapping[str, Any] | None) -> "Parameters":
        """Return a copy with overrides applied; values may be numbers (SI) or strings with a
        unit (``{"margin": "21bar", "omega_p": "1500rpm"}``).

        Parameters
        ----------
        overrides : mapping of str to number or str, or None
            ``{key: value}``: numbers [SI] or strings with a unit; ``None`` or empty changes nothing.
        """
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise LspumpTypeError(
                f"overrides must be a mapping of parameter keys to values, got "
                f"{type(overrides).__name__}"
            )
        plain = {k: override_value(k, v) for k, v in overrides.items() if "." not in k}
        own = {k: v for k, v in overrides.items() if "." in k}
        if own:
            plain["circuit"] = self._circuit_with(own)
        return dataclasses.replace(self, **plain)

    def atypical(self) -> list[str]:
        """Messages for every value outside its typical range (empty when all are typical)."""
        out = []
        for f in dataclasses.fields(self):
            md = f.metadata
            if md["check"] != "number":
                continue
            v = getattr(self, f.name)
            if not md["typical"].contains(v):
                unit = md["unit"] or "-"
                out.append(
                    f"parameter {f.name} ({md['description']}) = {v:g} {unit} is outside "
                    f"the typical range {md['typical'].text(unit)}"
                )
        return out

    # ------------------------------------------------------------------ introspection
    def to_records(self) -> list[dict[str, Any]]:
        """``[{"key", "value", "unit", "symbol", "description"}]``, values in SI (CLI contract);
        a circuit's component parameters follow as ``COMPONENT.KEY``."""
        recs = [
            {
                "key": f.name,
                "value": getattr(self, f.name),
                "unit": f.metadata["unit"],
                "symbol": f.metadata["symbol"],
                "description": f.metadata["description"],
            }
            for f in dataclasses.fields(self)
            if f.name != "circuit"
        ]
        if self.circuit is not None:
            for spec in self.circuit.components:
                inst = self.system.component(spec.name)
                if inst.legacy:
                    continue
                for ps in inst.parameters:
                    recs.append(
                        {
                            "key": f"{spec.name}.{ps.key}",
                            "value": spec.value(ps.key),
                            "unit": ps.unit,
                            "symbol": "-",
                            "description": ps.description,
                        }
                    )
        return recs

    def to_dict(self) -> dict[str, Any]:
        """``{key: SI value}`` of every field; ``circuit`` (as a plain mapping) only when the set
        has components, so a thesis set's dictionary is what it always was."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "circuit"}
        if self.circuit is not None:
            d["circuit"] = self.circuit.to_dict()
        return d


_FIELDS = {f.name: f for f in dataclasses.fields(Parameters)}


def check_key(key: str) -> dataclasses.Field:
    """Return the field for ``key`` or raise an error that suggests the closest valid names.

    Parameters
    ----------
    key : str
        A parameter key.
    """
    if not isinstance(key, str):
        raise LspumpError(f"parameter key {key!r} is not a text")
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


def override_value(key: str, value: Any) -> Any:
    """The SI value of one override: a number (SI) or a text with a unit (``"21bar"``)."""
    f = check_key(key)
    if f.metadata["check"] == "choice":
        if not isinstance(value, str):
            raise LspumpError(f"parameter {key}: {value!r} is not one of {', '.join(LOAD_MODELS)}")
        return value
    if isinstance(value, str):
        return parse_quantity(value, f.metadata["unit"] or None, what=f"parameter {key}")
    if not is_real(value):
        raise LspumpError(
            f"parameter {key}: {value!r} is not a number (nor a text with a unit)",
            argument=key,
            value=value,
            valid="a number (SI) or a text with a unit",
        )
    return float(value)


def parameter_info(key: str) -> dict[str, Any]:
    """Unit, symbol, description and ranges of a parameter key.

    Parameters
    ----------
    key : str
        A :class:`Parameters` field; an unknown key is an error with the closest names.
    """
    md = check_key(key).metadata
    out = {"key": key, "unit": md["unit"], "symbol": md["symbol"], "description": md["description"]}
    if md["check"] == "number":
        out.update(
            physical=(md["physical"].lo, md["physical"].hi),
            typical=(md["typical"].lo, md["typical"].hi),
            integer=md["integer"],
        )
    return out
