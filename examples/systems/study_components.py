"""The study only a system model can make (issue 17, item 6; docs/components.md):

(a) how an LS signal line (damping nozzle, line volume, bleed) moves scenario 2's Hopf point:
    continuation in ``ls_line.nozzle_diameter`` (lspump.continuation), the stability map over
    nozzle diameter x line volume (eigenvalues at the trim) with the simulated hunting
    amplitude where it is unstable, and the critical actuator damping K_AG (the thesis
    scenario's own Hopf parameter, 11.777 N s/m without a line) along the nozzle diameter;
(b) how a second consumer at a lower load pressure, with and without a pre-compensator,
    changes the hunting (eigenvalues at the trim; simulated peak-to-peak of x1 and x4);
(c) whether the pump's pressure cut-off explains the margin droop that Ch. 4.1 reports
    (2.9 MPa falling to as low as 2.6 MPa above about 13 MPa): margin against load pressure on
    the test bed (set table2, load pressure an input) with a cut-off near its maximum.

Run from the repository root (about 3-5 minutes on one core)::

    .venv/bin/python examples/systems/study_components.py

It writes docs/figures/components_*.png and examples/systems/study_components.json (every
number of docs/components.md's study with its method).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math
import tempfile
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import lspump  # noqa: E402
from lspump.errors import ParameterRangeWarning  # noqa: E402
from lspump.model.components.base import ComponentSpec  # noqa: E402
from lspump.model.equations import default_inputs  # noqa: E402
from lspump.model.system import Circuit  # noqa: E402

for _mod in ("lines", "valves", "cylinder"):  # register the component types (until the
    importlib.import_module(f"lspump.model.components.{_mod}")  # package does it itself)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FIG = ROOT / "docs" / "figures"
S2_LINE = HERE / "scenario2_ls_line.toml"
OUT_JSON = HERE / "study_components.json"
RHO = 850.0
CD = 0.62

warnings.simplefilter("ignore", ParameterRangeWarning)  # the maps go past typical ranges


# ============================================================================ helpers
def max_real(p) -> tuple[float, float]:
    """(largest real part [rad/s], frequency of that eigenvalue [Hz]) at the trim."""
    op = lspump.trim(p)
    ev = np.asarray(op.eigenvalues)
    i = int(np.argmax(ev.real))
    return float(ev[i].real), float(abs(ev[i].imag) / (2 * math.pi))


def _trim_state(p):
    op = lspump.trim(p)
    return p.system.state_names, [float(x) for x in op.state]


def set_spool_displacement(p, on: bool):
    """The same circuit with the pump's option spool_displacement set: the PDFCV's ends sweep
    A_A x5 out of the LS port's node, the flow the damping nozzle throttles. The system-file
    reader turns it on whenever there is an LS line; off, the line is only a lag of the
    sensed pressure (the comparison shows which of the two does what)."""
    comps = []
    for c in p.circuit.components:
        if c.type == "pump":
            opts = (("spool_displacement", True),) if on else ()
            c = ComponentSpec(c.type, c.name, opts, c.ports, c.values)
        comps.append(c)
    return dataclasses.replace(p, circuit=Circuit(tuple(comps), p.circuit.source))


VARIANTS = {
    "bleed": ("bleed 0.4 mm (the file's)", {}, True),
    "no_bleed": ("no bleed", {"ls_line.bleed_diameter": 0.0}, True),
    "bleed_lag_only": ("bleed 0.4 mm, no spool displacement flow", {}, False),
    "no_bleed_lag_only": (
        "no bleed, no spool displacement flow",
        {"ls_line.bleed_diameter": 0.0},
        False,
    ),
}


def s2_line(variant: str, **over):
    _, base, sd = VARIANTS[variant]
    p = lspump.load(str(S2_LINE), {**base, **over})
    return set_spool_displacement(p, sd)


def hunting_amplitude(p, t_end=2.5, window=0.5):
    """Peak-to-peak of x1 [Pa] and x4 [m] over the last ``window`` s of a simulation from the
    trim with x1 raised by 0.1 % (0 where the hunting decays)."""
    op = lspump.trim(p)
    x0 = np.array(op.state, dtype=float)
    x0[p.system.index("x1")] *= 1.001
    res = lspump.simulate(p, t_end=t_end, x0=x0, dt_save=2e-4)
    df = res.to_frame()
    t = df["t [s]"].to_numpy()
    m = t >= t_end - window
    x1 = df["x1 [Pa]"].to_numpy()[m]
    x4 = df["x4 [m]"].to_numpy()[m]
    return float(np.ptp(x1)), float(np.ptp(x4)), float(np.mean(x1))


def _mm_ticks(ax, ticks=(0.2, 0.5, 1.0, 2.0)):
    """Plain millimetre tick labels on a log axis."""
    from matplotlib.ticker import FixedLocator, NullLocator

    ax.xaxis.set_major_locator(FixedLocator(list(ticks)))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([f"{t:g}" for t in ticks])


def critical(fun, lo, hi, tol=1e-4):
    """Bisection of the sign change of ``fun`` (unstable > 0) on [lo, hi] in log space;
    ``"unstable"`` / ``"stable"`` when both ends are so (no sign change)."""
    flo, fhi = fun(lo), fun(hi)
    if (flo > 0) == (fhi > 0):
        return "unstable" if flo > 0 else "stable"
    a, b = math.log(lo), math.log(hi)
    for _ in range(60):
        m = 0.5 * (a + b)
        fm = fun(math.exp(m))
        if (fm > 0) == (flo > 0):
            a = m
        else:
            b = m
        if b - a < tol:
            break
    return math.exp(0.5 * (a + b))


# ============================================================================ (a)
def study_ls_line(quick: bool) -> dict:
    out: dict = {"system_file": str(S2_LINE.relative_to(ROOT))}
    ref = lspump.trim(lspump.load("thesis-scenario2"))
    ev = np.asarray(ref.eigenvalues)
    i = int(np.argmax(ev.real))
    out["scenario2_without_line"] = {
        "max_real_rad_s": float(ev[i].real),
        "frequency_hz": float(abs(ev[i].imag) / (2 * math.pi)),
    }
    # --- continuation in the nozzle diameter (equilibria, Hopf points) at V = 0.1 L
    out["continuation"] = {}
    curves = {}
    for v in VARIANTS:
        p = s2_line(v)
        t0 = time.time()
        r = lspump.continuation(p, "ls_line.nozzle_diameter", 0.15e-3, 3e-3, cycles=False)
        eq = r.equilibria
        curves[v] = (eq["value"].to_numpy(), eq["max_real"].to_numpy())
        out["continuation"][v] = {
            "label": VARIANTS[v][0],
            "range_m": [0.15e-3, 3e-3],
            "equilibria": int(len(eq)),
            "wall_s": round(time.time() - t0, 2),
            "hopf": [
                {
                    "nozzle_diameter_m": h.value,
                    "frequency_hz": h.frequency_hz,
                    "criticality": h.criticality,
                    "l1": h.l1,
                    # the operating point there: pump and load pressure, the FCV's margin
                    "x1_Pa": (h.state or {}).get("x1"),
                    "x3_Pa": (h.state or {}).get("x3"),
                    "ls_line_p_Pa": (h.state or {}).get("ls_line.p"),
                }
                for h in r.hopf_points
            ],
            "max_real_at_0p8mm": max_real(s2_line(v, **{"ls_line.nozzle_diameter": 0.8e-3}))[0],
        }
    # --- the stability map: nozzle diameter x line volume
    nd = 8 if quick else 14
    nv = 6 if quick else 10
    dn = np.geomspace(0.15e-3, 3e-3, nd)
    vol = np.geomspace(1e-6, 1e-3, nv)
    maps = {}
    for v in VARIANTS:
        g = np.full((nv, nd), np.nan)
        for iv, V in enumerate(vol):
            for idn, d in enumerate(dn):
                try:
                    g[iv, idn] = max_real(
                        s2_line(v, **{"ls_line.nozzle_diameter": d, "ls_line.volume": V})
                    )[0]
                except lspump.LspumpError:
                    pass
        maps[v] = g
    # the operating point along d_n (it does not depend on the volume): with a bleed the
    # divider lowers the sensed pressure, so the pump's pressure and the FCV's flow fall
    a_o = lspump.load("thesis-scenario2").A_o
    op_line = {}
    for v in VARIANTS:
        rows = []
        for d in dn:
            st = dict(zip(*_trim_state(s2_line(v, **{"ls_line.nozzle_diameter": d}))))
            dp = st["x1"] - st["x3"]
            rows.append(
                {
                    "x1_Pa": st["x1"],
                    "x3_Pa": st["x3"],
                    "ls_line_p_Pa": st["ls_line.p"],
                    "fcv_flow_m3_s": CD * a_o * math.sqrt(2 * max(dp, 0.0) / RHO),
                }
            )
        op_line[v] = rows
    # hunting amplitude (simulation) over the map, the file's variant
    amp1 = np.full((nv, nd), np.nan)
    amp4 = np.full((nv, nd), np.nan)
    for iv, V in enumerate(vol):
        for idn, d in enumerate(dn):
            try:
                a1, a4, _ = hunting_amplitude(
                    s2_line("bleed", **{"ls_line.nozzle_diameter": d, "ls_line.volume": V})
                )
            except lspump.LspumpError:
                continue
            amp1[iv, idn], amp4[iv, idn] = a1, a4
    out["map"] = {
        "method": "largest real part of the trim Jacobian's eigenvalues (drift states held); "
        "amplitude: peak-to-peak of x1 and x4 over 2.0-2.5 s of a simulation from the trim with "
        "x1 + 0.1 % (file's variant)",
        "nozzle_diameter_m": dn.tolist(),
        "volume_m3": vol.tolist(),
        "max_real_rad_s": {v: maps[v].tolist() for v in VARIANTS},
        "stable_fraction": {v: float(np.mean(maps[v] < 0)) for v in VARIANTS},
        "operating_point_along_nozzle": op_line,
        "x1_p2p_Pa": amp1.tolist(),
        "x4_p2p_m": amp4.tolist(),
    }
    # --- the critical actuator damping K_AG (scenario 2's Hopf parameter) along d_n
    kag_d = np.geomspace(0.2e-3, 3e-3, 5 if quick else 8)
    out["K_AG_critical"] = {
        "method": "bisection (log space, 1e-4) of the sign of the largest real part at the trim "
        "in K_AG on [0.5, 200] N s/m, V = 0.1 L",
        "thesis_scenario2_without_line": critical(
            lambda k: max_real(lspump.load("thesis-scenario2", {"K_AG": k}))[0], 0.5, 200.0
        ),
        "nozzle_diameter_m": kag_d.tolist(),
    }
    for v in VARIANTS:
        vals = []
        for d in kag_d:
            vals.append(
                critical(
                    lambda k, d=d, v=v: max_real(
                        s2_line(v, K_AG=k, **{"ls_line.nozzle_diameter": d})
                    )[0],
                    0.5,
                    200.0,
                )
            )
        out["K_AG_critical"][v] = vals
    # --- the hunting with the file's line against scenario 2 (simulation)
    a1, a4, m1 = hunting_amplitude(lspump.load("thesis-scenario2"), t_end=4.0, window=1.0)
    b1, b4, n1 = hunting_amplitude(s2_line("bleed"), t_end=4.0, window=1.0)
    c1, c4, o1 = hunting_amplitude(s2_line("no_bleed"), t_end=4.0, window=1.0)
    out["hunting_file_line"] = {
        "method": "peak-to-peak over 3-4 s of a simulation from the trim with x1 + 0.1 %",
        "scenario2": {"x1_p2p_Pa": a1, "x4_p2p_m": a4, "x1_mean_Pa": m1},
        "with_line_bleed": {"x1_p2p_Pa": b1, "x4_p2p_m": b4, "x1_mean_Pa": n1},
        "with_line_no_bleed": {"x1_p2p_Pa": c1, "x4_p2p_m": c4, "x1_mean_Pa": o1},
    }
    # --- figures
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for v, (x, y) in curves.items():
        ax.plot(x * 1e3, y, label=VARIANTS[v][0])
        for h in out["continuation"][v]["hopf"]:
            ax.plot(h["nozzle_diameter_m"] * 1e3, 0.0, "ko")
            n_hopf = getattr(ax, "_n_hopf", 0)
            ax._n_hopf = n_hopf + 1  # type: ignore[attr-defined]
            ax.annotate(
                f"Hopf {h['nozzle_diameter_m'] * 1e3:.3f} mm, {h['frequency_hz']:.1f} Hz",
                (h["nozzle_diameter_m"] * 1e3, 0.0),
                textcoords="offset points",
                xytext=(8, 18 + 14 * n_hopf),
                fontsize=8,
                arrowprops={"arrowstyle": "-", "lw": 0.5},
            )
    ax.axhline(
        out["scenario2_without_line"]["max_real_rad_s"],
        color="grey",
        ls="--",
        label="scenario 2 without a line",
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xscale("log")
    _mm_ticks(ax)
    ax.set_xlabel("LS-line nozzle diameter [mm]")
    ax.set_ylabel("largest real part at trim [rad/s]")
    ax.set_title("Scenario 2 + LS line (0.1 L): continuation in ls_line.nozzle_diameter")
    ax.legend(fontsize=8)
    fig.savefig(FIG / "components_ls_line_continuation.png", dpi=120)

    fig = Figure(figsize=(15, 4.0), layout="constrained")
    axs = fig.subplots(1, 5)
    lim = float(np.nanmax(np.abs([maps[v] for v in VARIANTS])))
    for ax, v in zip(axs[:4], VARIANTS):
        m = ax.pcolormesh(
            dn * 1e3, vol * 1e6, maps[v], cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest"
        )
        ax.contour(dn * 1e3, vol * 1e6, maps[v], levels=[0.0], colors="k")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _mm_ticks(ax, (0.2, 0.5, 1.0, 2.0))
        ax.set_xlabel("nozzle diameter [mm]")
        ax.set_title(VARIANTS[v][0], fontsize=9)
    axs[0].set_ylabel("LS-line volume [cm³]")
    fig.colorbar(m, ax=axs[3], label="largest real part [rad/s]")
    m = axs[4].pcolormesh(dn * 1e3, vol * 1e6, amp1 / 1e6, cmap="viridis", shading="nearest")
    axs[4].contour(dn * 1e3, vol * 1e6, maps["bleed"], levels=[0.0], colors="w")
    axs[4].set_xscale("log")
    axs[4].set_yscale("log")
    _mm_ticks(axs[4], (0.2, 0.5, 1.0, 2.0))
    axs[4].set_xlabel("nozzle diameter [mm]")
    axs[4].set_title("x1 peak-to-peak [MPa] (bleed 0.4 mm)", fontsize=9)
    fig.colorbar(m, ax=axs[4])
    fig.suptitle("Scenario 2 + LS line: stability map (eigenvalues at trim; black: boundary)")
    fig.savefig(FIG / "components_ls_line_map.png", dpi=120)
    return out


# ============================================================================ (b)
def two_consumer_file(folder: Path, aux: bool, comp: str, p_aux: float, area: float) -> Path:
    """Scenario 2's pump driving the thesis's motor through a section (its FCV area, no
    compensator, no check: the thesis's FCV) and optionally a cylinder at ``p_aux`` [Pa]."""
    force = p_aux * math.pi / 4 * 0.08**2
    text = f"""[system]
pump = "thesis-scenario2"
name = "two-consumers"
source = "lspump study (examples/systems/study_components.py)"

[[section]]
name = "main"
area = {37.5e-6!r}
compensator = "none"
check = false
[section.motor]
V_L = 0.002
V_m = 5e-5
b_m = 15.0
J_m = 1.0
"""
    if aux:
        text += f"""
[[section]]
name = "aux"
area = {area!r}
compensator = "{comp}"
[section.cylinder]
bore = 0.08
rod = 0.045
stroke = 3.0
mass = 500.0
force = {force!r}
viscous = 2000.0
dead_volume = 0.0005
initial_position = 0.1
"""
    f = folder / f"two_{int(aux)}_{comp}_{p_aux:.0f}.toml"
    f.write_text(text)
    return f


def study_second_consumer(quick: bool) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="lspump-study-"))
    out: dict = {
        "circuit": "thesis-scenario2 pump; section 'main' = the thesis's FCV (37.5 mm^2, no "
        "compensator, no check) and motor (V_L 2 L, V_m 5e-5 m^3/rad, b_m 15, J_m 1); section "
        "'aux' = an 80 mm cylinder (500 kg, b 2000 N s/m) at a lower load pressure, its area "
        "chosen for the same aux flow with and without the pre-compensator (6 bar)",
    }
    base = lspump.load(str(two_consumer_file(folder, False, "none", 0.0, 0.0)))
    op_b = lspump.trim(base)
    op_s = lspump.trim(lspump.load("thesis-scenario2"))
    ev_b = np.sort_complex(np.asarray(op_b.eigenvalues))
    ev_s = np.sort_complex(np.asarray(op_s.eigenvalues))
    out["check_main_only_vs_thesis_scenario2"] = {
        "max_abs_eigenvalue_difference_rad_s": float(np.max(np.abs(ev_b - ev_s))),
        "x1_main_only_Pa": float(op_b.state[0]),
        "x1_thesis_Pa": float(op_s.state[0]),
    }
    q_unit = CD * 1e-6 * math.sqrt(2 * 6e5 / RHO)  # 1 mm^2 compensated: 1.40 L/min
    a1, a4, m1 = hunting_amplitude(base, t_end=4.0, window=1.0)
    mr, fr = max_real(base)
    out["main_only"] = {
        "max_real_rad_s": mr,
        "frequency_hz": fr,
        "x1_p2p_Pa": a1,
        "x4_p2p_m": a4,
        "x1_mean_Pa": m1,
    }
    rows = []
    cases = [
        (p, a)
        for a in (10e-6, 30e-6)
        for p in ([3e6, 7e6] if quick else [2e6, 4e6, 6e6, 8e6, 10e6])
    ]
    for p_aux, a_pre in cases:
        q_target = q_unit * a_pre / 1e-6
        for comp in ("none", "pre"):
            if comp == "pre":
                area = a_pre
            else:  # the area that passes q_target at the trim's drop (three passes)
                area = a_pre
                for _ in range(3):
                    p = lspump.load(str(two_consumer_file(folder, True, comp, p_aux, area)))
                    s = dict(zip(p.system.state_names, lspump.trim(p).state))
                    dp = s["x1"] - s["aux.p"] - 5e4
                    area = q_target / (CD * math.sqrt(2 * dp / RHO))
            p = lspump.load(str(two_consumer_file(folder, True, comp, p_aux, area)))
            op = lspump.trim(p)
            s = dict(zip(p.system.state_names, map(float, op.state)))
            mr, fr = max_real(p)
            a1, a4, m1 = hunting_amplitude(p, t_end=4.0, window=1.0)
            a_cap = math.pi / 4 * 0.08**2
            rows.append(
                {
                    "p_aux_Pa": p_aux,
                    "aux_flow_target_m3_s": q_target,
                    "compensator": comp,
                    "aux_area_m2": area,
                    "aux_flow_m3_s": s["aux.v"] * a_cap,
                    "x1_trim_Pa": s["x1"],
                    "max_real_rad_s": mr,
                    "frequency_hz": fr,
                    "x1_p2p_Pa": a1,
                    "x4_p2p_m": a4,
                    "x1_mean_Pa": m1,
                }
            )
    out["rows"] = rows
    # control: the main consumer alone with its FCV area raised to pass the same total flow
    # (does the second consumer act through its flow, i.e. the pump's stroke, or its load?)
    controls = []
    for a_pre in (10e-6, 30e-6):
        q_aux = q_unit * a_pre / 1e-6
        s0 = dict(zip(*_trim_state(base)))
        q_main = s0["main.omega"] * 5e-5
        ctl = lspump.load("thesis-scenario2", {"A_o": 37.5e-6 * (q_main + q_aux) / q_main})
        st = dict(zip(*_trim_state(ctl)))
        mr, fr = max_real(ctl)
        c1, c4, cm = hunting_amplitude(ctl, t_end=4.0, window=1.0)
        controls.append(
            {
                "A_o_m2": ctl.A_o,
                "total_flow_m3_s": st["x8"] * 5e-5,
                "flow_target_m3_s": q_main + q_aux,
                "x6_m": st["x6"],
                "max_real_rad_s": mr,
                "frequency_hz": fr,
                "x1_p2p_Pa": c1,
                "x4_p2p_m": c4,
            }
        )
    out["control_same_total_flow_one_consumer"] = controls
    out["x6_main_only_m"] = dict(zip(*_trim_state(base)))["x6"]
    out["method"] = (
        "trim eigenvalues (drift state aux.x held); simulation 4 s from the trim with x1 + 0.1 %, "
        "peak-to-peak over 3-4 s"
    )
    # figure
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    axs = fig.subplots(1, 3)
    styles = [
        (c, a, col, mk)
        for a, col in ((10e-6, "C0"), (30e-6, "C3"))
        for c, mk in (("none", "o-"), ("pre", "s--"))
    ]
    for comp, a_pre, col, mk in styles:
        rr = [
            r
            for r in rows
            if r["compensator"] == comp
            and abs(r["aux_flow_target_m3_s"] - q_unit * a_pre / 1e-6) < 1e-9
        ]
        if not rr:
            continue
        x = [r["p_aux_Pa"] / 1e6 for r in rr]
        lab = ("no compensator" if comp == "none" else "pre-compensator") + (
            f", {q_unit * a_pre / 1e-6 * 6e4:.0f} L/min"
        )
        axs[0].plot(x, [r["max_real_rad_s"] for r in rr], mk, color=col, label=lab, mfc="none")
        axs[1].plot(x, [r["x1_p2p_Pa"] / 1e6 for r in rr], mk, color=col, mfc="none")
        axs[2].plot(x, [r["x4_p2p_m"] * 1e3 for r in rr], mk, color=col, mfc="none")
    for ctl, col in zip(controls, ("C0", "C3")):
        lab = f"one consumer, same total flow ({ctl['total_flow_m3_s'] * 6e4:.0f} L/min)"
        axs[0].axhline(ctl["max_real_rad_s"], color=col, ls=":", label=lab)
        axs[1].axhline(ctl["x1_p2p_Pa"] / 1e6, color=col, ls=":")
        axs[2].axhline(ctl["x4_p2p_m"] * 1e3, color=col, ls=":")
    axs[0].axhline(out["main_only"]["max_real_rad_s"], color="grey", ls="--", label="main only")
    axs[1].axhline(out["main_only"]["x1_p2p_Pa"] / 1e6, color="grey", ls="--")
    axs[2].axhline(out["main_only"]["x4_p2p_m"] * 1e3, color="grey", ls="--")
    axs[0].set_ylabel("largest real part at trim [rad/s]")
    axs[1].set_ylabel("x1 peak-to-peak [MPa]")
    axs[2].set_ylabel("x4 peak-to-peak [mm]")
    for ax in axs:
        ax.set_xlabel("second consumer's load pressure [MPa]")
    axs[0].legend(fontsize=7)
    fig.suptitle("Scenario 2 + a second consumer at a lower load pressure (all unstable)")
    fig.savefig(FIG / "components_second_consumer.png", dpi=120)
    return out


# ============================================================================ (c)
def study_cutoff(quick: bool) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="lspump-study-"))
    loads = np.linspace(2e6, 24e6, 45 if quick else 221)
    out: dict = {
        "method": "trim of the test-bed set table2 (500 rpm, FCV 6.51 mm^2, margin 2.9 MPa, load "
        "pressure an input) with a [pressure_cutoff] (RE 92701 DR spool; lspump's defaults "
        "for its spool, spring and lap) at each load pressure; margin = x1 - p_load",
        "thesis": "Ch. 4.1: margin 2.9 MPa, falling to as low as 2.6 MPa above about 13 MPa; "
        "flow reduced where the pump reaches its maximum operating pressure (Fig. 22)",
        "p_load_Pa": loads.tolist(),
        "curves": {},
    }

    def curve(p):
        u0 = default_inputs(p)
        m, q = [], []
        for pl in loads:
            u = np.array(u0, dtype=float)
            u[2] = pl
            try:
                op = lspump.trim(p, u)
            except lspump.LspumpError:
                m.append(float("nan"))
                q.append(float("nan"))
                continue
            x1 = float(op.state[0])
            m.append(x1 - pl)
            dp = max(x1 - pl, 0.0)
            q.append(CD * p.A_o * math.sqrt(2 * dp / p.rho))
        return m, q

    m, q = curve(lspump.load("table2"))
    out["curves"]["table2"] = {"margin_Pa": m, "fcv_flow_m3_s": q}
    m, q = curve(lspump.load("table2", {"ls_droop": 0.07}))
    out["curves"]["table2_ls_droop_0.07"] = {"margin_Pa": m, "fcv_flow_m3_s": q}
    # 22.6 MPa: the setting that gives the thesis's 2.6 MPa margin at 20 MPa load
    for setting in (21e6, 22.6e6, 25e6):
        f = folder / f"cutoff_{setting / 1e6:g}.toml"
        f.write_text(
            '[system]\npump = "table2"\nname = "table2-cutoff"\n\n[pressure_cutoff]\n'
            f"setting = {setting!r}\n"
        )
        m, q = curve(lspump.load(str(f)))
        out["curves"][f"cutoff_{setting / 1e6:g}MPa"] = {
            "setting_Pa": setting,
            "margin_Pa": m,
            "fcv_flow_m3_s": q,
        }
    # the margin at the loads the thesis names
    pick = {}
    for name, c in out["curves"].items():
        mm = np.array(c["margin_Pa"])
        pick[name] = {
            f"{pl / 1e6:.0f}MPa": float(np.interp(pl, loads, mm))
            for pl in (5e6, 13e6, 16e6, 18e6, 20e6)
        }
    out["margin_at"] = pick
    # where the margin first falls 0.3 MPa below its value at 5 MPa (the thesis's droop size)
    where = {}
    for name, c in out["curves"].items():
        mm = np.array(c["margin_Pa"])
        m5 = float(np.interp(5e6, loads, mm))
        below = np.nonzero(mm < m5 - 0.3e6)[0]
        where[name] = float(loads[below[0]]) if len(below) else None
        # the load range over which the margin falls from -0.05 MPa to -0.3 MPa below m5
        b05 = np.nonzero(mm < m5 - 0.05e6)[0]
        where[name + "_band_Pa"] = (
            float(loads[below[0]] - loads[b05[0]]) if len(below) and len(b05) else None
        )
    out["load_at_0.3MPa_droop_Pa"] = where
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    axs = fig.subplots(1, 2)
    for name, c in out["curves"].items():
        axs[0].plot(loads / 1e6, np.array(c["margin_Pa"]) / 1e6, label=name)
        axs[1].plot(loads / 1e6, np.array(c["fcv_flow_m3_s"]) * 6e4, label=name)
    axs[0].fill_between(
        [13, 20],
        2.6,
        2.9,
        color="orange",
        alpha=0.25,
        label="Ch. 4.1: 2.9 -> 2.6 MPa above ~13 MPa",
    )
    axs[0].set_ylim(0, 3.5)
    axs[0].set_xlabel("load pressure [MPa]")
    axs[0].set_ylabel("margin x1 - p_load [MPa]")
    axs[1].set_xlabel("load pressure [MPa]")
    axs[1].set_ylabel("FCV flow [L/min]")
    axs[0].legend(fontsize=7)
    fig.suptitle("Test bed (table2): does the pressure cut-off explain the margin droop?")
    fig.savefig(FIG / "components_cutoff_droop.png", dpi=120)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grids (a smoke run)")
    ap.add_argument("--only", choices=("a", "b", "c"), help="one part only")
    args = ap.parse_args()
    FIG.mkdir(parents=True, exist_ok=True)
    result = json.loads(OUT_JSON.read_text()) if OUT_JSON.exists() and args.only else {}
    parts = {
        "a": ("ls_line", study_ls_line),
        "b": ("second_consumer", study_second_consumer),
        "c": ("cutoff", study_cutoff),
    }
    for key, (name, fun) in parts.items():
        if args.only and key != args.only:
            continue
        t0 = time.time()
        result[name] = fun(args.quick)
        result[name]["wall_s"] = round(time.time() - t0, 1)
        print(f"{name}: {result[name]['wall_s']} s")
    result["lspump_version"] = getattr(lspump, "__version__", "")
    OUT_JSON.write_text(json.dumps(result, indent=1, default=float))
    print(f"wrote {OUT_JSON}")


if __name__ == "__main__":
    main()
