"""The python-control objects (``LoopTransfer.ss``, ``LoopTransfer.tf``,
``Linearization.to_statespace()``) give the right numbers with python-control's OWN functions,
for every scenario and saturation case.

References, independent of python-control and of the scaled realisation:

* G(s) = C (sI − A)⁻¹ B evaluated in 40-digit arithmetic (mpmath) on the SI matrices;
* poles and zeros: lspump's (``LoopTransfer.poles``/``.zeros``), each certified by a Newton
  step of det(sI − A) or of the Rosenbrock determinant in 40 digits;
* time responses: matrix exponentials of augmented systems (SciPy ``expm`` at every time);
* closed loops: the Jacobian's eigenvalues (positive loop closure, Eq. 32);
* margins and encirclements: crossings of lspump's own G(jω) refined by root finding.

The table in docs/python_control.md lists the same function x system grid.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import control
import mpmath as mp
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from lspump.model import equations as model
from lspump.model import sets as P
from lspump.solve import linearization as Lz
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L

#: every scenario of Ch. 6, the issue's margin variant, the printed set and the test bed
SYSTEMS = {
    "scenario1": ("thesis", {}),
    "scenario2": ("thesis-scenario2", {}),
    "scenario3": ("thesis-scenario3", {}),
    "scenario2-margin22bar": ("thesis-scenario2", {"margin": "22bar"}),
    "appendix-c": ("appendix-c", {}),
    "table2": ("table2", {}),
}
CASES = ("actuator", "spool")
#: (system, case) whose G(s) is zero to round-off: no zeros, margins or crossings exist
DEGENERATE = {
    ("scenario3", "spool"): "G = 0 to round-off: the spool rests on its stop and the "
    "control chamber is vented (x2 = P_tank), so the routed df2/dx4 = -1.8e-14 is "
    "the round-off of 0; the case has no linear range (lspump df says so)"
}
#: what is still defined for a zero G: its poles (A'), responses (zero) and closed loops
DEFINED_FOR_ZERO_G = (
    "poles",
    "damp",
    "dcgain",
    "evalfr",
    "frequency_response",
    "bode_plot",
    "nyquist_response",
    "feedback",
    "step_response",
    "impulse_response",
    "forced_response",
)
FORMS = ("ss", "tf")
DPS = 40


@lru_cache(maxsize=None)
def _op(system: str):
    name, over = SYSTEMS[system]
    return O.trim(P.load(name, dict(over)))


@lru_cache(maxsize=None)
def _G(system: str, case: str):
    return L.loop_transfer(_op(system), case)


def _sys(system, case, form):
    G = _G(system, case)
    return G, (G.ss if form == "ss" else G.tf)


def _mp_G(A, B, C, s) -> complex:
    """C (sI − A)⁻¹ B (first input and output) in 40-digit arithmetic, on SI matrices."""
    with mp.workdps(DPS):
        n = A.shape[0]
        M = mp.matrix(n, n)
        for i in range(n):
            for j in range(n):
                M[i, j] = (mp.mpc(s) if i == j else 0) - mp.mpf(float(A[i, j]))
        x = mp.lu_solve(M, mp.matrix([mp.mpf(float(b)) for b in B]))
        return complex(sum(mp.mpf(float(C[k])) * x[k] for k in range(n)))


@lru_cache(maxsize=None)
def _ref_response(system: str, case: str, omegas: tuple) -> np.ndarray:
    G = _G(system, case)
    return np.array([_mp_G(G.A, G.B[:, 0], G.C[0], 1j * w) for w in omegas])


def _omega(G) -> np.ndarray:
    """A log grid plus every resonance of G (where errors would show)."""
    res = [abs(r.imag) for r in np.concatenate([G.poles, G.zeros]) if abs(r.imag) > 1e-2]
    return np.unique(np.concatenate([np.geomspace(0.1, 1e5, 25), res]))


def _rel(a, b) -> float:
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def _match(got, want, rtol):
    """Every root of ``want`` matched one to one by a root of ``got`` within ``rtol``·max(1, |r|)."""
    got = list(np.asarray(got, complex))
    want = np.asarray(want, complex)
    assert len(got) == want.size, (np.sort_complex(got), np.sort_complex(want))
    for w in want:
        k = int(np.argmin([abs(g - w) for g in got]))
        assert abs(got[k] - w) <= rtol * max(1.0, abs(w)), (got[k], w)
        got.pop(k)


def _time_grid(G) -> np.ndarray:
    """0.3 s (the slowest stable mode of each set is slower; unstable ones grow little)."""
    return np.linspace(0.0, 0.3, 601)


def _scaled(G):
    T = G._scale
    return G.A * T[None, :] / T[:, None], G.B / T[:, None], G.C * T[None, :]


def _expm_step(A, B, C, t, kind):
    """Exact step / impulse / ramp response from augmented matrix exponentials."""
    n, m = A.shape[0], B.shape[1]
    out = []
    for tk in t:
        if kind == "impulse":
            out.append(C @ expm(A * tk) @ B)
        elif kind == "step":
            M = np.zeros((n + m, n + m))
            M[:n, :n], M[:n, n:] = A, B
            out.append(C @ expm(M * tk)[:n, n:])
        else:  # ramp u = t: states (x, v = t, w = 1)
            M = np.zeros((n + 2, n + 2))
            M[:n, :n], M[:n, n] = A, B[:, 0]
            M[n, n + 1] = 1.0
            out.append(C @ expm(M * tk)[:n, n + 1 : n + 2])
    return np.array(out)  # (n_t, p, m)


# ---------------------------------------------------------------------- the references
def _certify(A, b, c, roots, kind: str, rtol: float = 1e-7) -> None:
    """Each root is a root of det(sI − A) (``kind="pole"``) or of the Rosenbrock determinant
    det[[sI − A, −b], [c, 0]] (``"zero"``, the invariant zeros) of the SI matrices: the
    40-digit Newton step from it is below ``rtol`` of its magnitude."""
    n = A.shape[0]
    with mp.workdps(DPS):
        m = n + (kind == "zero")
        R = mp.matrix(m, m)
        for i in range(n):
            for j in range(n):
                R[i, j] = -mp.mpf(float(A[i, j]))
        if kind == "zero":
            for i in range(n):
                R[i, n] = -mp.mpf(float(b[i]))
                R[n, i] = mp.mpf(float(c[i]))

        def det(s):
            M = R.copy()
            for i in range(n):
                M[i, i] += s
            return mp.det(M)

        for r in roots:
            s = mp.mpc(complex(r))
            h = mp.mpf(1e-12) * max(1, abs(s))
            d = (det(s + h) - det(s - h)) / (2 * h)
            assert abs(det(s) / d) <= rtol * max(1.0, abs(r)), (kind, r)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("system", SYSTEMS)
def test_references_lspump_roots_certified_in_40_digits(system, case):
    """lspump's own poles and zeros (the references below) are certified in 40 digits."""
    if (system, case) in DEGENERATE:
        pytest.skip(DEGENERATE[(system, case)])
    G = _G(system, case)
    _certify(G.A, G.B[:, 0], G.C[0], G.poles, "pole")
    _certify(G.A, G.B[:, 0], G.C[0], G.zeros, "zero")


# ---------------------------------------------------------------------- LoopTransfer
def check_poles(G, sys, key):
    _match(control.poles(sys), G.poles, 1e-8)


def check_zeros(G, sys, key):
    _match(control.zeros(sys), G.zeros, 1e-7)


def check_pole_zero_map(G, sys, key):
    pzm = control.pole_zero_map(sys)
    _match(pzm.poles, G.poles, 1e-8)
    _match(pzm.zeros, G.zeros, 1e-7)


def check_damp(G, sys, key):
    wn, zeta, poles = control.damp(sys, doprint=False)
    ref = G.poles
    for w, z, p in zip(wn, zeta, poles):
        k = int(np.argmin(np.abs(ref - p)))
        assert w == pytest.approx(abs(ref[k]), rel=1e-8)
        assert z == pytest.approx(-ref[k].real / abs(ref[k]), rel=1e-6, abs=1e-12)


def check_dcgain(G, sys, key):
    ref = _mp_G(G.A, G.B[:, 0], G.C[0], 0.0)
    assert _rel(control.dcgain(sys), ref) < 1e-8


def check_evalfr(G, sys, key):
    for w in (1.0, 47.5 * 2 * np.pi, 3e3):
        ref = _mp_G(G.A, G.B[:, 0], G.C[0], 1j * w)
        assert _rel(control.evalfr(sys, 1j * w), ref) < 1e-8
        assert _rel(sys(1j * w), ref) < 1e-8


def check_frequency_response(G, sys, key):
    w = _omega(G)
    resp = control.frequency_response(sys, w)
    assert _rel(resp.complex, _ref_response(*key, tuple(w))) < 1e-7


def check_bode_plot(G, sys, key):
    import matplotlib.pyplot as plt

    w = _omega(G)
    ref = _ref_response(*key, tuple(w))
    cp = control.bode_plot(sys, w, deg=True)
    try:
        mag_ax, ph_ax = cp.axes[0, 0], cp.axes[1, 0]
        mag = mag_ax.get_lines()[0].get_ydata()
        ph = ph_ax.get_lines()[0].get_ydata()
    finally:
        plt.close(cp.figure)
    assert np.max(np.abs(mag / np.abs(ref) - 1)) < 1e-7
    dphi = (ph - np.degrees(np.angle(ref)) + 180) % 360 - 180  # equal modulo 360°
    assert np.max(np.abs(dphi)) < 1e-5


def _rhp_closed_loop(G) -> int:
    """RHP eigenvalues of the Jacobian: the positive loop u = y closed (Eq. 32)."""
    return int(np.sum(np.linalg.eigvals(G.op.jacobian()).real > 0))


def check_nyquist_response(G, sys, key):
    """python-control's Nyquist count for the negative-feedback picture L = −G: Z = N + P must
    be the Jacobian's RHP eigenvalue count, and N lspump's own winding number of +1 by G."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control's own "encirclements not integer"
        resp = control.nyquist_response(-sys, omega=L.frequency_grid(G))
    N = int(resp.count)
    assert N + G.open_loop_rhp_poles == _rhp_closed_loop(G)
    assert N == -D.winding_number(1.0, G.freqresp(L.frequency_grid(G)))


def check_feedback(G, sys, key):
    """``feedback(G, 1, sign=+1)``: the Jacobian's eigenvalues; ``sign=-1``: A' − BC's."""
    cl = control.feedback(sys, 1, sign=+1)
    _match(control.poles(cl), np.linalg.eigvals(G.op.jacobian()), 1e-7)
    _match(control.poles(control.feedback(sys, 1)), G.closed_loop_poles(-1.0), 1e-7)


def check_root_locus_map(G, sys, key):
    """root locus of 1 + k G: k = −1 is the positive loop, i.e. the Jacobian's eigenvalues."""
    rl = control.root_locus_map(sys, gains=[-1.0, 0.0])
    _match(rl.loci[0], np.linalg.eigvals(G.op.jacobian()), 1e-7)
    _match(rl.loci[1], G.poles, 1e-7)


def _crossings(G):
    """Phase crossovers (Im L = 0, Re L < 0) and gain crossovers (|L| = 1) of L = −G from
    lspump's own G(jω), on its resonance-refined grid up to 1e7 rad/s (above, the phase of L
    is −90° ± 1e-3°: 40-digit values at 1e6 .. 1e10), refined by Brent's method; ω = 0 is a
    phase crossover when L(0) < 0 (python-control reports it too)."""
    w = np.unique(np.r_[L.frequency_grid(G), np.geomspace(1e6, 1e7, 200)])
    Lw = -G.freqresp(w)

    def Lf(x):
        return -G.freqresp(np.array([x]))[0]

    wpc, gm, wgc, pm = [], [], [], []
    if Lf(0.0).real < 0:
        wpc.append(0.0)
        gm.append(-1.0 / Lf(0.0).real)
    for k in np.nonzero(np.diff(np.sign(Lw.imag)) != 0)[0]:
        x = brentq(lambda v: Lf(v).imag, w[k], w[k + 1], xtol=1e-12, rtol=1e-13)
        if Lf(x).real < 0:
            wpc.append(x)
            gm.append(-1.0 / Lf(x).real)
    for k in np.nonzero(np.diff(np.sign(np.abs(Lw) - 1)) != 0)[0]:
        x = brentq(lambda v: abs(Lf(v)) - 1, w[k], w[k + 1], xtol=1e-12, rtol=1e-13)
        wgc.append(x)
        pm.append((np.degrees(np.angle(Lf(x))) + 180 + 180) % 360 - 180)
    return np.array(wpc), np.array(gm), np.array(wgc), np.array(pm)


def check_stability_margins(G, sys, key):
    """All margins of L = −G (``returnall=True``): crossover frequencies, gain and phase
    margins equal lspump's crossings; the default (minimal) margins are among them."""
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(-sys, returnall=True)
    r_wpc, r_gm, r_wgc, r_pm = _crossings(G)
    _match(wpc, r_wpc, 1e-6)
    np.testing.assert_allclose(np.asarray(gm)[np.argsort(wpc)], r_gm[np.argsort(r_wpc)], rtol=1e-6)
    _match(wgc, r_wgc, 1e-6)
    np.testing.assert_allclose(np.sort(np.asarray(pm)), np.sort(r_pm), rtol=1e-6, atol=1e-6)
    g1, p1, *_ = control.stability_margins(-sys)
    if r_gm.size:
        assert np.min(np.abs(g1 - r_gm)) <= 1e-6 * abs(g1) or np.isinf(g1)


def _check_time(G, sys, kind, degenerate=False):
    t = _time_grid(G)
    A, B, C = _scaled(G)
    ref = _expm_step(A, B, C, t, kind)[:, 0, 0]
    if kind == "step":
        y = control.step_response(sys, t).outputs
    elif kind == "impulse":
        y = control.impulse_response(sys, t).outputs
    else:
        y = control.forced_response(sys, t, t).outputs
    scale = np.max(np.abs(ref))
    if degenerate:  # G = 0 to round-off: both responses are round-off too
        assert scale < 1e-12 and np.max(np.abs(y)) < 1e-12
        return
    assert scale > 0
    assert np.max(np.abs(np.ravel(y) - ref)) <= 1e-6 * scale


def check_step_response(G, sys, key):
    _check_time(G, sys, "step", key in DEGENERATE)


def check_impulse_response(G, sys, key):
    _check_time(G, sys, "impulse", key in DEGENERATE)


def check_forced_response(G, sys, key):
    _check_time(G, sys, "ramp", key in DEGENERATE)


def check_conversion(G, sys, key):
    """ss2tf / tf2ss round trip: same poles and the same G(jω). (``ss2tf(G.ss)``'s numerator
    carries a round-off leading coefficient, ~1e-24 of the next, for the actuator case: SciPy
    warns BadCoefficients and its zeros are off (docs/python_control.md); ``G.tf`` is the exact
    transfer function.)"""
    from scipy.signal import BadCoefficients

    w = _omega(G)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BadCoefficients)
        other = control.ss2tf(sys) if isinstance(sys, control.StateSpace) else control.tf2ss(sys)
        _match(control.poles(other), G.poles, 1e-6)
        assert (
            _rel(control.frequency_response(other, w).complex, _ref_response(*key, tuple(w))) < 1e-6
        )


CHECKS = {n[6:]: f for n, f in dict(globals()).items() if n.startswith("check_")}


@pytest.mark.parametrize("function", CHECKS)
@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("system", SYSTEMS)
def test_python_control_function(system, case, form, function):
    if (system, case) not in DEGENERATE:
        G, sys = _sys(system, case, form)
        CHECKS[function](G, sys, (system, case))
        return
    if function not in DEFINED_FOR_ZERO_G:
        pytest.skip(DEGENERATE[(system, case)])
    from scipy.signal import BadCoefficients

    with warnings.catch_warnings():  # SciPy's true remark on a numerator of round-off
        warnings.simplefilter("ignore", BadCoefficients)
        G, sys = _sys(system, case, form)
        CHECKS[function](G, sys, (system, case))


def test_tf_has_real_polynomials_for_the_issue_cases():
    """The issue's failures: ``.tf`` raised TypeError (complex128) for thesis/actuator,
    scenario 2/actuator and scenario 2 spool with margin = 22 bar; ``control.zeros(G.ss)``
    gave -30±1380j, -99±4851j instead of -7.2±21j, +4620, -2439±6484j (thesis/actuator)."""
    for system, case in (
        ("scenario1", "actuator"),
        ("scenario2", "actuator"),
        ("scenario2-margin22bar", "spool"),
    ):
        tf = _G(system, case).tf
        assert np.isrealobj(tf.num[0][0]) and np.isrealobj(tf.den[0][0])
    z = np.sort_complex(control.zeros(_G("scenario1", "actuator").ss))
    for target in (-7.24 + 21.07j, -7.24 - 21.07j, 4620.2, -2439.1 + 6484.4j):
        assert np.min(np.abs(z - target)) < 0.1


def test_slycot_backs_python_control():
    """python-control converts transfer functions to state space with SLICOT when slycot is
    installed (a dependency of lspump). Without it (SciPy's tf2ss) G.tf's time responses are
    1e-4 off and ``stability_margins`` of scenario 2's actuator loop reports a spurious
    phase crossover at 1.3e9 rad/s (measured)."""
    assert control.slycot_check(), "slycot is missing: pip install slycot"


def test_conjugate_symmetric_rejects_an_unpaired_root():
    with pytest.raises(L.LspumpError, match="no conjugate"):
        L._conjugate_symmetric(np.array([1 + 2j, 3 + 0j]))


# ---------------------------------------------------------------------- Linearization
@lru_cache(maxsize=None)
def _lin(system: str):
    return Lz.linearize(_op(system).params, _op(system))


def _mp_dc(lin) -> np.ndarray:
    """−C A⁻¹ B + D in 40 digits, SI."""
    with mp.workdps(DPS):
        X = mp.inverse(mp.matrix(lin.A.tolist())) * mp.matrix(lin.B.tolist())
        Cm = mp.matrix(lin.C.tolist())
        return np.array((-(Cm * X)).tolist(), dtype=float) + lin.D


@pytest.mark.parametrize("system", SYSTEMS)
def test_linearization_statespace(system):
    lin = _lin(system)
    sys = lin.to_statespace()
    n = lin.A.shape[0]
    assert sys.state_labels == [f"{s}_scaled" for s in lin.state_names]
    assert sys.input_labels == list(lin.input_names)
    assert sys.output_labels == list(lin.output_names)
    # poles: the operating point's eigenvalues
    _match(control.poles(sys), lin.op.eigenvalues, 1e-8)
    # dcgain: every channel against 40 digits
    dc = control.dcgain(sys)
    ref = _mp_dc(lin)
    big = np.abs(ref) > 1e-12 * np.abs(ref).max()
    np.testing.assert_allclose(dc[big], ref[big], rtol=1e-7)
    # frequency response of every channel at a few frequencies
    for w in (0.5, 300.0, 5e3):
        H = control.frequency_response(sys, [w]).complex[..., 0]
        for j in range(lin.B.shape[1]):
            for i in (0, n, n + 1):  # x1, swash angle, margin
                r = _mp_G(lin.A, lin.B[:, j], lin.C[i], 1j * w) + lin.D[i, j]
                assert _rel(H[i, j], r) < 1e-7, (i, j, w)
    # step response of every channel against the matrix exponential, on the SI matrices
    t = np.linspace(0.0, 0.2, 201)
    resp = control.step_response(sys, t)
    A, B, C = lin.A, lin.B, lin.C
    T = lin.state_scale
    ref_t = _expm_step(A / T[:, None] * T[None, :], B / T[:, None], C * T[None, :], t, "step")
    ref_t = ref_t + lin.D[None]
    y = np.moveaxis(resp.outputs, -1, 0)  # (n_t, p, m)
    scale = np.max(np.abs(ref_t), axis=0)
    ok = scale > 0
    assert np.all(np.max(np.abs(y - ref_t), axis=0)[ok] <= 1e-6 * scale[ok])
    # invariant zeros of the main channels (A_o -> x1, omega_p -> swash angle): 40 digits
    for out, inp in (("x1", "A_o"), ("swash_angle", "omega_p")):
        i, j = lin.output_names.index(out), lin.input_names.index(inp)
        zs = control.zeros(sys[i, j])
        assert zs.size > 0
        _certify(lin.A, lin.B[:, j], lin.C[i], zs, "zero", rtol=1e-6)
    # the SI realisation is still there on request, same poles
    raw = lin.to_statespace(scaled=False)
    assert raw.state_labels == list(lin.state_names)
    _match(control.poles(raw), lin.op.eigenvalues, 1e-6)


def test_linearization_initial_response_uses_scaled_states():
    """``initial_response`` of the scaled realisation from ``x0 / state_scale`` is the SI
    model's free response."""
    lin = _lin("scenario1")
    sys = lin.to_statespace()
    x0 = np.zeros(8)
    x0[0] = 1e5  # 1 bar on x1
    t = np.linspace(0, 0.05, 51)
    y = control.initial_response(sys, t, x0 / lin.state_scale).outputs
    T = lin.state_scale
    As = lin.A * T[None, :] / T[:, None]
    ref = np.array([(lin.C * T[None, :]) @ expm(As * tk) @ (x0 / T) for tk in t]).T
    assert np.max(np.abs(y[0] - ref[0])) <= 1e-6 * np.max(np.abs(ref[0]))
    assert model.STATE_SCALE["x1"] == lin.state_scale[0]
