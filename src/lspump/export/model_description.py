"""The FMU's variables and ``modelDescription.xml`` (FMI 2.0 and 3.0, model exchange).

One variable table (:func:`variables`) serves both FMI versions, the C wrapper's
value-reference layout and the documentation:

==========================  ===========  ============================================
block                        causality    what
==========================  ===========  ============================================
``x1`` .. ``x8``             output       the states (Eq. 1; a system's states by name)
``der(x1)`` ..               local        their derivatives (Eqs. 4-22)
``A_o``, ``omega_p``         input        FCV area [m²], pump speed [rad/s]
``p_load``                   input        load pressure [Pa], test-bed mode only
``swash_angle`` ..           output       every signal of ``OUTPUT_NAMES`` (Eqs. 5-7, 9, 13, 17)
``beta``, ``K_AG``, ..       parameter    the model constants (``CONSTANT_NAMES``), tunable
==========================  ===========  ============================================
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model import equations as model
from ..model.parameters import parameter_info

__all__ = [
    "FmuVariable",
    "CONSTANT_INFO",
    "variables",
    "fmi_unit",
    "model_description_xml",
    "input_indices",
    "output_names",
]

#: unit and meaning of the model constants that are not parameter-set fields [lspump units]
CONSTANT_INFO = {
    "s2r": ("", "sqrt(2/rho) of the orifice equation (Eq. 2), rho the oil density [sqrt(m^3/kg)]"),
    "A_bias": ("m^2", "bias piston area (Eq. 4, Eq. 21; R1)"),
    "A_control": ("m^2", "control piston area (Eq. 8, Eq. 21; R1)"),
    "A_A": ("m^2", "PDFCV spool end area (Eq. 12)"),
    "pid": ("m", "pi d: PDFCV metering perimeter (Eq. 9)"),
    "dp_lam": ("Pa", "orifice laminar-transition pressure drop (sqrt regularisation)"),
    "K_ff": ("m", "static flow-force coefficient (Eq. 13; R3)"),
    "x_null": (
        "m",
        "PDFCV null position, x_null = margin A_A / k_spool - x_p (R2): sets the margin",
    ),
    "m_act": ("kg", "actuator moving mass m_1 + m_2 (Eq. 21)"),
    "Ci_per_w2": ("kg m^2", "swivel-torque coefficient N M_p r^2 / 2 (Eqs. 17-19)"),
    "C_p": ("m^3", "swivel-torque pressure coefficient (Eq. 19)"),
    "x4_min": ("m", "PDFCV lower stop position"),
    "x4_max": ("m", "PDFCV upper stop position"),
    "k_ss": ("N/m", "PDFCV end-stop contact stiffness (penalty)"),
    "c_ss": ("N s/m", "PDFCV end-stop contact damping"),
    "k_sa": ("N/m", "actuator end-stop contact stiffness (penalty)"),
    "c_sa": ("N s/m", "actuator end-stop contact damping"),
    "band": ("Pa", "band below P_tank in which a falling pressure is stopped"),
    "droop": ("-", "LS-line sensed-pressure loss per Pa of load above the knee (0 = none)"),
    "droop_knee": ("Pa", "load pressure where the margin droop starts"),
    "droop_width": ("Pa", "smoothing width of the droop knee"),
}

_DERIVATIVE_UNIT = {"Pa": "Pa/s", "m": "m/s", "m/s": "m/s2", "rad/s": "rad/s2"}
_BASE = {
    "kg": {"kg": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
}


@dataclass(frozen=True)
class FmuVariable:
    """One FMU variable: value reference, FMI attributes, SI unit (FMI spelling) and meaning."""

    name: str
    vr: int
    causality: str
    variability: str
    initial: str | None
    start: float | None
    unit: str | None
    description: str
    nominal: float | None = None
    derivative_of: int | None = None  # value reference of the state


def fmi_unit(unit: str | None) -> str | None:
    """lspump's unit text in the FMI spelling (``m^3/rad`` -> ``m3/rad``, ``N s/m`` ->
    ``N.s/m``); ``None`` for dimensionless.

    Parameters
    ----------
    unit : str or None
        lspump's unit text (``"m^3/rad"``); ``None`` or ``"-"`` for dimensionless.
    """
    if unit in (None, "", "-", "1"):
        return None
    return unit.replace("^", "").replace(" ", ".")


def _base_exponents(unit: str) -> dict[str, int]:
    """SI base exponents of an FMI unit name such as ``N.s/m`` or ``m3/rad``."""
    out: dict[str, int] = {}
    parts = unit.split("/")
    for k, part in enumerate(parts):
        sign = 1 if k == 0 else -1
        for tok in part.split("."):
            m = re.fullmatch(r"([A-Za-z]+)(-?\d*)", tok)
            if not m or m.group(1) not in _BASE:
                raise ValueError(f"unit {unit!r}: unknown token {tok!r}")
            p = int(m.group(2) or 1) * sign
            for base, e in _BASE[m.group(1)].items():
                out[base] = out.get(base, 0) + e * p
    return {k: v for k, v in out.items() if v}


def _constant_unit_description(name: str) -> tuple[str | None, str]:
    if name in CONSTANT_INFO:
        unit, desc = CONSTANT_INFO[name]
    else:
        info = parameter_info(name)
        unit, desc = info["unit"], info["description"]
    return fmi_unit(unit), desc


def _state_info(sysm, i: int, n: str) -> tuple[str, str, float]:
    """Unit, label and nominal of state ``n`` (the thesis's tables for the thesis's states)."""
    if sysm.is_thesis:
        return model.STATE_UNITS[n], model.STATE_LABELS[n], model.STATE_SCALE[n]
    return sysm.state_units[n], sysm.state_labels[n], float(sysm.scale[i])


def _derivative_unit(unit: str) -> str | None:
    """FMI unit of the time derivative of a state of unit ``unit``."""
    if unit in _DERIVATIVE_UNIT:
        return _DERIVATIVE_UNIT[unit]
    u = fmi_unit(unit)
    if u is None:
        return "1/s"
    return f"{u}.s-1" if "/" not in u else f"{u}/s"


def _constant_info_system(sysm, name: str) -> tuple[str | None, str]:
    """Unit and meaning of a constant of a system: a component's ``NAME.KEY`` from its
    parameter spec, else the thesis's constants."""
    if name in sysm.component_constants:
        comp_name, _, key = name.rpartition(".")
        comp = sysm.component(comp_name)
        for spec in comp.parameters:
            if spec.key == key:
                return fmi_unit(spec.unit), f"{comp_name} ({comp.type}): {spec.description}"
    return _constant_unit_description(name)


def variables(
    load_model, x0: np.ndarray, u0: np.ndarray, c: np.ndarray, params_used: list[int]
) -> list[FmuVariable]:
    """The FMU's variables in value-reference order (see the module table).

    ``x0``: start state [SI]; ``u0``: the model inputs; ``c``: the constants vector;
    ``params_used``: indices into the system's constant names the equations depend on.
    States, their units, labels and nominal values, the inputs (the system's
    ``used_inputs``), the outputs and the constants all come from the system of
    ``load_model``.

    Parameters
    ----------
    load_model : str or Structure
        The model key (``p.model_key``: ``"motor"``, ``"testbed"`` or a circuit's structure).
    x0 : ndarray
        Start state [SI].
    u0 : ndarray
        Start inputs [SI] (A_o [m²], omega_p [rad/s], p_load [Pa], then component inputs).
    c : ndarray
        The constants vector [SI] (:func:`lspump.model.equations.constants`).
    params_used : list of int
        Indices into the system's ``constant_names`` the equations depend on (the FMU's
        tunable parameters).
    """
    from ..model.system import system_for

    sysm = system_for(load_model)
    names = sysm.state_names
    nx = len(names)
    info = [_state_info(sysm, i, n) for i, n in enumerate(names)]
    out: list[FmuVariable] = []
    for i, n in enumerate(names):
        unit, label, nominal = info[i]
        out.append(
            FmuVariable(
                n,
                i,
                "output",
                "continuous",
                "exact",
                float(x0[i]),
                fmi_unit(unit),
                label,
                nominal=nominal,
            )
        )
    for i, n in enumerate(names):
        unit, label, _ = info[i]
        out.append(
            FmuVariable(
                f"der({n})",
                nx + i,
                "local",
                "continuous",
                "calculated",
                None,
                _derivative_unit(unit),
                f"time derivative of the {label}",
                derivative_of=i,
            )
        )
    vr = 2 * nx
    labels = {
        "A_o": "flow control valve (FCV) orifice area",
        "omega_p": "pump shaft speed",
        "p_load": "load pressure (test-bed mode, Ch. 4.1)",
    }
    for k in input_indices(load_model):
        n = sysm.input_names[k]
        if n in labels:
            unit, label = model.INPUT_UNITS[n], labels[n]
        else:
            comp, spec = sysm.input_specs[n]
            unit, label = spec.unit, f"{comp.name} ({comp.type}): {spec.description}"
        out.append(
            FmuVariable(
                n,
                vr,
                "input",
                "continuous",
                None,
                float(u0[k]),
                fmi_unit(unit),
                label,
            )
        )
        vr += 1
    for n in output_names(load_model):
        out.append(
            FmuVariable(
                n,
                vr,
                "output",
                "continuous",
                "calculated",
                None,
                fmi_unit(model.OUTPUT_UNITS[n]),
                _OUTPUT_LABELS[n],
            )
        )
        vr += 1
    for k in params_used:
        n = sysm.constant_names[k]
        punit, desc = _constant_info_system(sysm, n)
        out.append(FmuVariable(n, vr, "parameter", "tunable", "exact", float(c[k]), punit, desc))
        vr += 1
    return out


_OUTPUT_LABELS = {
    "swash_angle": "swash-plate angle (Eq. 7)",
    "margin_pressure": "margin pressure x1 - x3",
    "pump_flow": "pump flow (Eq. 5)",
    "fcv_flow": "flow control valve flow (Eq. 6)",
    "pdfcv_flow": "PDFCV flow into the control chamber (Eq. 9)",
    "flow_force": "static flow force on the PDFCV spool (Eq. 13)",
    "swivel_torque": "swivel torque on the swash plate (Eqs. 17-19)",
}


def input_indices(load_model) -> list[int]:
    """Indices into the model's inputs ``u`` (the system's ``input_names``) that are FMU
    inputs: the inputs the system's components use (``System.used_inputs``: ``A_o``,
    ``omega_p`` with the motor; ``p_load`` too on the test bed).

    Parameters
    ----------
    load_model : str or Structure
        The model key (``p.model_key``).
    """
    from ..model.system import system_for

    sysm = system_for(load_model)
    return [sysm.input_names.index(n) for n in sysm.used_inputs]


@lru_cache(maxsize=32)
def _output_keys(load_model) -> frozenset:
    import casadi as ca

    from ..model.system import system_for

    sysm = system_for(load_model)
    x = ca.SX.sym("x", sysm.n_x)
    u = ca.SX.sym("u", sysm.n_u)
    c = ca.SX.sym("c", len(sysm.constant_names))
    _, outs = model.equations(
        [x[i] for i in range(sysm.n_x)],
        [u[i] for i in range(sysm.n_u)],
        [c[i] for i in range(c.shape[0])],
        model._casadi_ops(),
        load_model,
    )
    return frozenset(outs)


def output_names(load_model) -> list[str]:
    """The FMU's outputs: the signals of ``OUTPUT_NAMES`` the system computes (all of them in
    the thesis's circuits; ``fcv_flow`` only with the thesis's FCV).

    Parameters
    ----------
    load_model : str or Structure
        The model key (``p.model_key``).
    """
    if isinstance(load_model, str):
        return list(model.OUTPUT_NAMES)
    keys = _output_keys(load_model)
    return [k for k in model.OUTPUT_NAMES if k in keys]


def _g(v: float) -> str:
    return repr(float(v))


def model_description_xml(
    vars_: list[FmuVariable],
    *,
    fmi_version: str,
    model_name: str,
    model_identifier: str,
    guid: str,
    description: str,
    generation_tool: str,
    generation_time: str,
    stop_time: float,
    source_file: str,
) -> str:
    """``modelDescription.xml`` text for FMI ``"2.0"`` or ``"3.0"`` (model exchange, no event
    indicators, directional derivatives, FMU state get/set/serialize).

    Parameters
    ----------
    vars_ : list of FmuVariable
        The variables (:func:`variables`), in value-reference order.
    fmi_version : {"2.0", "3.0"}
        The FMI standard.
    model_name, model_identifier : str
        The model's name and the C identifier of its functions and library.
    guid : str
        The FMU's GUID (``instantiationToken`` in FMI 3.0).
    description, generation_tool, generation_time : str
        Free text, the tool and the ISO 8601 time written into the description.
    stop_time : float
        The default experiment's stop time [s], > 0.
    source_file : str
        The C source file listed for building from source.
    """
    units = sorted({v.unit for v in vars_ if v.unit} | ({"s"} if fmi_version == "3.0" else set()))
    nx = sum(v.derivative_of is not None for v in vars_)
    if fmi_version == "2.0":
        root = ET.Element(
            "fmiModelDescription",
            {
                "fmiVersion": "2.0",
                "modelName": model_name,
                "guid": guid,
                "description": description,
                "generationTool": generation_tool,
                "generationDateAndTime": generation_time,
                "variableNamingConvention": "structured",
                "numberOfEventIndicators": "0",
            },
        )
        me = ET.SubElement(
            root,
            "ModelExchange",
            {
                "modelIdentifier": model_identifier,
                "canNotUseMemoryManagementFunctions": "true",
                "canGetAndSetFMUstate": "true",
                "canSerializeFMUstate": "true",
                "providesDirectionalDerivative": "true",
            },
        )
        sf = ET.SubElement(me, "SourceFiles")
        ET.SubElement(sf, "File", {"name": source_file})
    else:
        root = ET.Element(
            "fmiModelDescription",
            {
                "fmiVersion": "3.0",
                "modelName": model_name,
                "instantiationToken": guid,
                "description": description,
                "generationTool": generation_tool,
                "generationDateAndTime": generation_time,
                "variableNamingConvention": "structured",
            },
        )
        ET.SubElement(
            root,
            "ModelExchange",
            {
                "modelIdentifier": model_identifier,
                "canGetAndSetFMUState": "true",
                "canSerializeFMUState": "true",
                "providesDirectionalDerivatives": "true",
                "needsCompletedIntegratorStep": "false",
            },
        )
    ud = ET.SubElement(root, "UnitDefinitions")
    for u in units:
        e = ET.SubElement(ud, "Unit", {"name": u})
        ET.SubElement(e, "BaseUnit", {k: str(v) for k, v in _base_exponents(u).items()})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0.0", "stopTime": _g(stop_time), "tolerance": "1e-06"},
    )
    mv = ET.SubElement(root, "ModelVariables")
    if fmi_version == "2.0":
        for v in vars_:
            a = {
                "name": v.name,
                "valueReference": str(v.vr),
                "description": v.description,
                "causality": v.causality,
                "variability": v.variability,
            }
            if v.initial:
                a["initial"] = v.initial
            sv = ET.SubElement(mv, "ScalarVariable", a)
            r = {}
            if v.unit:
                r["unit"] = v.unit
            if v.derivative_of is not None:
                r["derivative"] = str(v.derivative_of + 1)
            if v.nominal is not None:
                r["nominal"] = _g(v.nominal)
            if v.start is not None:
                r["start"] = _g(v.start)
            ET.SubElement(sv, "Real", r)
    else:
        ET.SubElement(
            mv,
            "Float64",
            {
                "name": "time",
                "valueReference": str(len(vars_)),
                "causality": "independent",
                "variability": "continuous",
                "description": "simulation time",
                "unit": "s",
            },
        )
        for v in vars_:
            a = {
                "name": v.name,
                "valueReference": str(v.vr),
                "description": v.description,
                "causality": v.causality,
                "variability": v.variability,
            }
            if v.initial:
                a["initial"] = v.initial
            if v.unit:
                a["unit"] = v.unit
            if v.derivative_of is not None:
                a["derivative"] = str(v.derivative_of)  # FMI 3: the state's value reference
            if v.nominal is not None:
                a["nominal"] = _g(v.nominal)
            if v.start is not None:
                a["start"] = _g(v.start)
            ET.SubElement(mv, "Float64", a)
    ms = ET.SubElement(root, "ModelStructure")
    index = {v.vr: i + 1 for i, v in enumerate(vars_)}  # FMI 2: 1-based ModelVariables index
    outputs = [v for v in vars_ if v.causality == "output"]
    ders = [v for v in vars_ if v.derivative_of is not None]
    initial = [v for v in vars_ if v.initial == "calculated"]
    if fmi_version == "2.0":
        for tag, group in (
            ("Outputs", outputs),
            ("Derivatives", ders),
            ("InitialUnknowns", initial),
        ):
            g = ET.SubElement(ms, tag)
            for v in group:
                ET.SubElement(g, "Unknown", {"index": str(index[v.vr])})
    else:
        for v in outputs:
            ET.SubElement(ms, "Output", {"valueReference": str(v.vr)})
        for v in ders:
            ET.SubElement(ms, "ContinuousStateDerivative", {"valueReference": str(v.vr)})
        for v in initial:
            ET.SubElement(ms, "InitialUnknown", {"valueReference": str(v.vr)})
    assert nx == len(ders)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
