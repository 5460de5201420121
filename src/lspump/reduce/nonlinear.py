"""Nonlinear model order reduction by singular perturbation (lspump extension, Ch. 8 item 2).

The *fast* states are made quasi-steady: their rates are set to zero and the resulting
algebraic equations are solved for them at every step, so the reduced model is the
semi-explicit index-1 DAE

    dx_s/dt = f_s(x_s, z),    0 = g(x_s, z),    z = the fast states,

whose ODE part keeps only the *slow* states x_s. It is integrated by SUNDIALS IDAS (CasADi)
with the model's exact AD Jacobian, or, for checking, by SciPy's BDF on the reduced ODE with a
Newton solve of g = 0 inside every right-hand-side call (``Solver.reference()``).

Which states are fast follows the thesis set's time scales (participation factors of the
exact Jacobian, measured on ``thesis``): the spool pair x4, x5 (-102.7 ± 5043.6j rad/s, the
s² + 200 s + 2.545e7 pair of Eq. 30), then the control chamber with the actuator velocity
x2, x7 (-10.6 ± 876.2j rad/s), then the load x3, x8. The default reductions:

=====  ==========================  ==========================================================
order  slow states                 quasi-steady (algebraic)
=====  ==========================  ==========================================================
8      all                         none (the full model)
6      x1, x2, x3, x6, x7, x8      spool: x5 = 0 and the force balance (Eq. 12) gives x4
4      x1, x3, x6, x8              + control chamber flow balance (Eq. 8) and massless
                                   actuator force balance (Eq. 21) give x2 and x7
2      x1, x6                      + load: FCV flow = motor flow (Eq. 10), motor torque
                                   balance (Eq. 22) give x3 and x8
=====  ==========================  ==========================================================

(the test-bed model, without x3 and x8, has orders 6, 4, 2 the same way). Any other split is
``singular_perturbation(p, slow=(...))``.

A quasi-steady chamber does not cavitate: its algebraic equation is the volume balance of the
unfloored net flow (the model's ``net_discharge``/``net_control``/``net_load`` outputs), so the
pressure floor of the full model (docs/model.md) is not applied to it. Without that, a vented
control chamber (scenario 3) would leave the massless actuator of order 4 and 2 without the
damping that holds its velocity finite, and the DAE would lose index 1.

A system built from components (issue 17) has the same defaults for its pump, and a motor load
``NAME`` takes the place of x3, x8 (:func:`fast_pairs`); its load volume has no unfloored
net-flow output, so its quasi-steady equation is its (floored) rate. Other components' states
are slow unless ``slow`` says otherwise.

References: Kokotovic, Khalil & O'Reilly, *Singular Perturbation Methods in Control* (1986),
Ch. 1-2; Manring, *Hydraulic Control Systems* (2005), quasi-static valve and actuator models.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property, lru_cache
from types import SimpleNamespace
from typing import Any

import numpy as np

from .._check import integer
from .._numerics import damped_newton
from ..errors import LspumpError, LspumpTypeError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..solve.operating_point import OperatingPoint, check_inputs, trim
from ..solve.simulation import SimulationResult, check_time_grid
from ..solve.solver import Solver, as_solver

__all__ = [
    "FAST_PAIRS",
    "fast_pairs",
    "default_slow_states",
    "ReducedModel",
    "singular_perturbation",
    "reduced_jacobian",
]

#: Elimination order of the default reductions (fastest first, measured on ``thesis``).
FAST_PAIRS = (("x4", "x5"), ("x2", "x7"), ("x3", "x8"))

#: Pressure states: (output with the unfloored net inflow [m³/s], chamber volume constant)
_NET_FLOW = {
    "x1": ("net_discharge", "V_pd"),
    "x2": ("net_control", "V_c"),
    "x3": ("net_load", "V_L"),
}


def fast_pairs(key) -> tuple[tuple[str, str], ...]:
    """The pairs eliminated by the default reductions, fastest first: :data:`FAST_PAIRS` for
    the thesis's circuits; for a system built from components the pump's two pairs (every
    system has the thesis's pump) and, per motor load ``NAME`` (the thesis's motor, Eqs. 10,
    22, under its own name), ``(NAME.p, NAME.omega)`` in the place of ``(x3, x8)``. Other
    components' states stay slow unless named in ``slow``.

    Parameters
    ----------
    key : Parameters or str or Structure
        A parameter set or a model key (``p.model_key``).
    """
    from ..model.system import system_for

    k = key.model_key if isinstance(key, Parameters) else key
    sysm = system_for(k)
    if sysm.is_thesis:
        return FAST_PAIRS
    pairs = [("x4", "x5"), ("x2", "x7")]
    for comp in sysm.components_of("motor"):
        pr = (f"{comp.name}.p", f"{comp.name}.omega")
        if all(sysm.has(n) for n in pr):
            pairs.append(pr)
    return tuple(pairs)


def default_slow_states(p: Parameters | str, order: int) -> tuple[str, ...]:
    """The slow states of the default reduction of ``order`` (module table).

    Parameters
    ----------
    p : Parameters or str
        A parameter set or a load model name (``"motor"``, ``"testbed"``).
    order : int
        Number of slow states, 1 .. n − 1.
    """
    names = model.state_names(p)
    n = len(names)
    order = integer(order, "order", lo=1, hi=n)
    orders = [n]
    fast: list[str] = []
    chosen: tuple[str, ...] | None = None if order != n else ()
    for pair in fast_pairs(p):
        if all(k in names for k in pair):
            fast += pair
            orders.append(n - len(fast))
            if n - len(fast) == order:
                chosen = tuple(fast)
    if chosen is None:
        lm = p.model_key if isinstance(p, Parameters) else p
        raise LspumpError(
            f"order must be one of {', '.join(map(str, orders))} for the {lm} "
            f"model ({n} states; {n} itself is the full model), got {order!r}",
            argument="order",
            value=order,
            valid=", ".join(map(str, orders)),
        )
    return tuple(k for k in names if k not in chosen)


class _CasadiOps:
    """The math back end of :func:`lspump.model.equations.equations` for CasADi SX."""

    def __getattr__(self, name):
        import casadi as ca

        return ca.if_else if name == "where" else getattr(ca, name)


@lru_cache(maxsize=32)
def _build(load_model: str, slow: tuple[str, ...]):
    """CasADi expressions and functions of one reduction (scaled states), cached."""
    import casadi as ca

    from ..model.system import system_for

    sysm = system_for(load_model)
    names = model.state_names(load_model)
    S = model.state_scale(load_model)
    si = [names.index(k) for k in slow]
    fi = [i for i in range(len(names)) if i not in si]
    xs = ca.SX.sym("xs", len(si))
    z = ca.SX.sym("z", len(fi))
    c = ca.SX.sym("c", len(sysm.constant_names))
    n_u = sysm.n_u
    u = ca.SX.sym("u", n_u)
    parts = [None] * len(names)
    for k, i in enumerate(si):
        parts[i] = xs[k] * S[i]
    for k, i in enumerate(fi):
        parts[i] = z[k] * S[i]
    rates, outs = model.equations(
        parts,
        [u[i] for i in range(n_u)],
        [c[i] for i in range(c.shape[0])],
        _CasadiOps(),
        load_model,
    )
    cidx = {k: j for j, k in enumerate(sysm.constant_names)}
    ode = ca.vertcat(*[rates[i] / S[i] for i in si])
    alg, no_cavitation = [], []
    for i in fi:
        name = names[i]
        net = _NET_FLOW.get(name)
        if net is not None and net[0] in outs:
            # volume balance without the pressure floor (module docstring)
            alg.append(c[cidx["beta"]] / c[cidx[net[1]]] * outs[net[0]] / S[i])
            no_cavitation.append(name)
        else:
            alg.append(rates[i] / S[i])
    alg = ca.vertcat(*alg)
    pvec = ca.vertcat(xs, c, u)
    x_full = ca.SX.sym("x", len(names))
    full_rates, _ = model.equations(
        [x_full[i] for i in range(len(names))],
        [u[i] for i in range(n_u)],
        [c[i] for i in range(c.shape[0])],
        _CasadiOps(),
        load_model,
    )
    return SimpleNamespace(
        names=names,
        S=S,
        si=si,
        fi=fi,
        xs=xs,
        z=z,
        c=c,
        u=u,
        ode=ode,
        alg=alg,
        no_cavitation=tuple(no_cavitation),
        f_ode=ca.Function("f_ode", [xs, z, c, u], [ode]),
        f_alg=ca.Function("f_alg", [z, pvec], [alg, ca.jacobian(alg, z)]),
        f_full=ca.Function("f_full", [x_full, u, c], [ca.vertcat(*full_rates)]),
        dae={"x": xs, "z": z, "p": ca.vertcat(c, u), "ode": ode, "alg": alg},
    )


def reduced_jacobian(J: np.ndarray, slow_idx, fast_idx) -> np.ndarray:
    """Schur complement J_ss − J_sf J_ff⁻¹ J_fs: the Jacobian of the reduced model on its slow
    manifold (the linear singular perturbation of ``J``), same units as ``J``.

    Parameters
    ----------
    J : ndarray
        The full Jacobian (n, n).
    slow_idx, fast_idx : sequence of int
        Indices of the slow and the fast states.
    """
    J = np.asarray(J, dtype=float)
    s, f = list(slow_idx), list(fast_idx)
    if not f:
        return J[np.ix_(s, s)].copy()
    try:
        X = np.linalg.solve(J[np.ix_(f, f)], J[np.ix_(f, s)])
    except np.linalg.LinAlgError:
        raise SolverError(
            "singular perturbation: the fast block of the Jacobian is singular "
            "(the quasi-steady states are not determined)"
        ) from None
    return J[np.ix_(s, s)] - J[np.ix_(s, f)] @ X


@dataclass(frozen=True)
class ReducedModel:
    """A singular-perturbation reduction of the pump model.

    Attributes
    ----------
    params : Parameters
    slow, fast : tuple of str
        Slow (integrated) and quasi-steady (algebraic) states, in model order.
    inputs : ndarray
        Constant inputs (A_o [m²], omega_p [rad/s], p_load [Pa]).
    parameter_set : str
    """

    params: Parameters
    slow: tuple[str, ...]
    fast: tuple[str, ...]
    inputs: np.ndarray
    parameter_set: str = ""

    @property
    def order(self) -> int:
        return len(self.slow)

    @property
    def _b(self):
        return _build(self.params.model_key, self.slow)

    @property
    def no_cavitation_states(self) -> tuple[str, ...]:
        """Quasi-steady pressures whose algebraic equation is the unfloored volume balance."""
        return self._b.no_cavitation

    # ---------------------------------------------------------------- algebra
    def fast_state(self, xs, guess=None, *, u=None) -> np.ndarray:
        """The quasi-steady states [SI] at slow state ``xs`` [SI] (damped Newton on g = 0 with
        its exact Jacobian, from ``guess`` or the equilibrium's values).

        Parameters
        ----------
        xs : array_like
            Slow state [SI], in the order of :attr:`slow`.
        guess : array_like, optional
            Newton start for the fast states [SI]; default the equilibrium's.
        u : array_like, optional
            Inputs (A_o [m²], omega_p [rad/s], p_load [Pa]); default the set's constants.
        """
        b = self._b
        if not b.fi:
            return np.zeros(0)
        u = self.inputs if u is None else np.asarray(u, float)
        xs = np.asarray(xs, float)
        if xs.shape != (len(b.si),):
            raise LspumpError(f"slow state must be {len(b.si)} numbers ({', '.join(self.slow)})")
        zs = (np.asarray(guess, float) if guess is not None else self._z_eq) / b.S[b.fi]
        pv = np.r_[xs / b.S[b.si], model.constants(self.params), u]

        def res(zz):
            return np.asarray(b.f_alg(zz, pv)[0]).ravel()

        def jac(zz):
            return np.asarray(b.f_alg(zz, pv)[1])

        z, nrm, _ = damped_newton(
            res,
            jac,
            zs,
            np.ones(len(b.fi)),
            tol=1e-10,
            max_iter=60,
            what="singular perturbation: quasi-steady states",
        )
        if not (np.all(np.isfinite(z)) and nrm < 1e-7):
            raise SolverError(
                f"singular perturbation: quasi-steady states not found at slow "
                f"state {dict(zip(self.slow, xs))} (scaled residual {nrm:.2e})"
            )
        return z * b.S[b.fi]

    def full_state(self, xs, guess=None) -> np.ndarray:
        """Slow state [SI] completed by its quasi-steady states: a point of the full model's
        state space on the slow manifold.

        Parameters
        ----------
        xs : array_like
            Slow state [SI], in the order of :attr:`slow`.
        guess : array_like, optional
            Newton start for the fast states [SI]; default the equilibrium's.
        """
        b = self._b
        x = np.empty(len(b.names))
        x[b.si] = xs
        x[b.fi] = self.fast_state(xs, guess)
        return x

    def rhs(self, xs, guess=None) -> np.ndarray:
        """dx_s/dt of the reduced model [SI per second].

        Parameters
        ----------
        xs : array_like
            Slow state [SI], in the order of :attr:`slow`.
        guess : array_like, optional
            Newton start for the fast states [SI]; default the equilibrium's.
        """
        x = self.full_state(xs, guess)
        b = self._b
        f = np.asarray(b.f_full(x, self.inputs, model.constants(self.params))).ravel()
        return f[b.si]

    @cached_property
    def _op(self) -> OperatingPoint:
        return trim(self.params, self.inputs)

    @cached_property
    def _z_eq(self) -> np.ndarray:
        return self._op.state[self._b.fi]

    @property
    def equilibrium(self) -> np.ndarray:
        """The slow part of the full model's equilibrium [SI] (every equilibrium of the full
        model lies on the slow manifold, and vice versa)."""
        return self._op.state[self._b.si]

    def jacobian(self, x=None) -> np.ndarray:
        """Reduced Jacobian at the full state ``x`` on the manifold (default the equilibrium)
        [SI], from the exact Jacobian (:func:`reduced_jacobian`).

        Parameters
        ----------
        x : array_like, optional
            A full state on the slow manifold [SI] (:meth:`full_state`); default the equilibrium.
        """
        x = self._op.state if x is None else np.asarray(x, float)
        b = self._b
        J = model.jacobian(self.params, x, self.inputs)
        J = self._alg_jacobian_rows(J, x)
        return reduced_jacobian(J, b.si, b.fi)

    def _alg_jacobian_rows(self, J: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The exact Jacobian with the fast rows of g (volume balances without the floor)
        instead of f's; identical to ``J`` wherever the floor is inactive."""
        b = self._b
        if not b.no_cavitation:
            return J
        import casadi as ca

        zz = x[b.fi] / b.S[b.fi]
        pv = np.r_[x[b.si] / b.S[b.si], model.constants(self.params), self.inputs]
        key = ("gx", self.params.model_key, self.slow)
        fn = _JAC_CACHE.get(key)
        if fn is None:
            allv = ca.vertcat(b.xs, b.z)
            fn = ca.Function("gx", [b.xs, b.z, b.c, b.u], [ca.jacobian(b.alg, allv)])
            _JAC_CACHE[key] = fn
        G = np.asarray(fn(pv[: len(b.si)], zz, model.constants(self.params), self.inputs))
        order = list(b.si) + list(b.fi)
        Jg = np.zeros((len(b.fi), len(b.names)))
        Jg[:, order] = G
        J = J.copy()
        S = b.S
        # G is d(g_scaled)/d(x_scaled); back to SI rows of f_i [x_i units / s]
        for k, i in enumerate(b.fi):
            J[i, :] = Jg[k] * S[i] / S
        return J

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the reduced model at the equilibrium [rad/s]."""
        ev = np.linalg.eigvals(self.jacobian())
        return ev[np.lexsort((ev.imag, np.abs(ev.imag)))]

    def hinf_error(self) -> float:
        """||G − G_r||_∞ / ||G||_∞ [-] of the linearisations (Eqs. 23-24) from the FCV area
        A_o to the discharge pressure x1: the full model's against the reduction's (the
        Schur-complement Jacobian, the quasi-steady states' feedthrough kept), on a frequency
        grid refined at its peak (:func:`lspump.reduce.linear.linf_norm`)."""
        import numpy as np

        from .linear import linf_norm

        op = self._op
        p = self.params
        if "A_o" not in p.system.used_inputs:
            raise LspumpError(
                "hinf_error: the H-inf error is that of G(s) from the FCV area A_o to x1, and "
                "this system has no thesis FCV (input A_o); compare the eigenvalues instead"
            )
        names = model.state_names(p)
        S = model.state_scale(p)
        A = op.jacobian() * S[None, :] / S[:, None]
        B = model.input_jacobian(p, op.state, self.inputs)[:, :1] / S[:, None]
        C = np.zeros((1, len(names)))
        C[0, names.index("x1")] = S[names.index("x1")]
        si = [names.index(k) for k in self.slow]
        fi = [names.index(k) for k in self.fast]
        Ar = self.jacobian() * S[si][None, :] / S[si][:, None]
        if fi:
            X = np.linalg.solve(A[np.ix_(fi, fi)], B[fi])
            Br = B[si] - A[np.ix_(si, fi)] @ X
        else:
            Br = B[si]
        Cr = C[:, si]
        Dr = np.zeros((1, 1))
        if fi:  # the quasi-steady output part: C_f z with z = −A_ff⁻¹(A_fs x_s + B_f u)
            Cf = C[:, fi]
            Y = np.linalg.solve(A[np.ix_(fi, fi)], A[np.ix_(fi, si)])
            Cr = Cr - Cf @ Y
            Dr = -Cf @ X

        def G(w, A=A, B=B, C=C):
            return np.array(
                [
                    (C @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, B))[0, 0]
                    for x in np.atleast_1d(w)
                ]
            )

        def Gr(w):
            return np.array(
                [
                    (Cr @ np.linalg.solve(1j * x * np.eye(Ar.shape[0]) - Ar, Br) + Dr)[0, 0]
                    for x in np.atleast_1d(w)
                ]
            )

        lam = np.abs(np.linalg.eigvals(A))
        w = np.unique(
            np.concatenate(
                [np.geomspace(1e-2, 10 * lam.max(), 1500), np.abs(np.linalg.eigvals(A).imag)]
            )
        )
        g, _ = linf_norm(G, w)
        e, _ = linf_norm(lambda x: G(x) - Gr(x), w)
        return float(e / g) if g > 0 else 0.0

    # ---------------------------------------------------------------- simulation
    def simulate(
        self,
        *,
        t_end: float = 2.0,
        x0=None,
        dt_save: float = 1e-3,
        solver: Solver | None = None,
        progress=None,
    ) -> SimulationResult:
        """Simulate the reduced model; returns a :class:`~lspump.solve.simulation.
        SimulationResult` with the *full* state (fast states from their algebraic equations),
        so every metric, plot and table of a full simulation applies.

        Parameters
        ----------
        t_end, dt_save : float
            End time and output step [s].
        x0 : array_like, optional
            A full initial state [SI]; its slow part is used, the fast part only as the Newton
            start of the consistent initial values. Default: the equilibrium.
        solver : Solver
            ``rtol``, ``atol`` (scaled states), ``max_steps``, ``max_order``; integrator
            ``"reference"`` = SciPy BDF with a Newton solve per call, anything else IDAS.
        progress : callable, optional
            ``progress(fraction, t)`` during the run.
        """
        solver = as_solver(solver)
        n_steps = check_time_grid(t_end, dt_save)
        b = self._b
        x0 = self._op.state if x0 is None else model.check_state(self.params, x0, "x0")
        xs0 = x0[b.si]
        z0 = self.fast_state(xs0, guess=x0[b.fi]) if b.fi else np.zeros(0)
        t = np.linspace(0.0, n_steps * dt_save, n_steps + 1)
        c = model.constants(self.params)
        t0 = time.perf_counter()
        if solver.integrator == "reference":
            X = self._simulate_reference(t, xs0, z0, solver)
            info: dict[str, Any] = {
                "integrator": "reference",
                "method": "SciPy BDF on the reduced ODE, Newton "
                "on the quasi-steady states per call",
            }
        else:
            X, stats = self._simulate_idas(t, xs0, z0, c, solver, progress)
            info = {
                "integrator": "idas",
                "method": "SUNDIALS IDAS (CasADi), index-1 DAE, exact AD Jacobian",
                **stats,
            }
        info = {**solver.to_dict(), **info}  # the integrator actually used wins
        info.update(
            wall_seconds=time.perf_counter() - t0,
            fallback=None,
            reduction={"order": self.order, "slow": list(self.slow), "fast": list(self.fast)},
        )
        U = np.broadcast_to(self.inputs, (t.size, len(self.inputs))).copy()
        return SimulationResult(
            self.params, t, X, U, info, f"{self.parameter_set or 'model'} (order {self.order})"
        )

    def _simulate_idas(self, t, xs0, z0, c, solver, progress):
        """IDAS over the output grid in pieces. A piece IDAS cannot finish (its Newton
        iteration on a kink of the algebraic equations: a stop engaging under a quasi-steady
        spool or a massless actuator) is halved and retried from a fresh consistent initial
        condition; an output step that still fails is integrated by the reference path.
        The number of such steps is returned in ``stats``."""
        b = self._b
        S = b.S
        X = np.empty((t.size, len(b.names)))
        X[0, b.si] = xs0
        X[0, b.fi] = z0
        n_total = t.size - 1
        dt = float(t[1] - t[0])
        pv = np.r_[c, self.inputs]
        stats = {"reference_steps": 0, "restarts": 0}
        ref_solver = solver.replace(integrator="reference")

        def run(k, m, xs, z):
            F = _idas(
                self.params.model_key,
                self.slow,
                m,
                dt,
                solver.rtol,
                solver.atol,
                solver.max_steps,
                solver.max_order,
            )
            try:
                with _quiet_stderr():
                    r = F(x0=xs, z0=z, p=pv)
            except RuntimeError:
                stats["restarts"] += 1
                if m > 1:
                    h = m // 2
                    xs, z = run(k, h, xs, z)
                    return run(k + h, m - h, xs, z)
                tt = np.array([t[k], t[k + 1]])
                Xr = self._simulate_reference(tt, xs * S[b.si], z * S[b.fi], ref_solver)
                stats["reference_steps"] += 1
                X[k + 1] = Xr[-1]
                return Xr[-1, b.si] / S[b.si], Xr[-1, b.fi] / S[b.fi]
            XS = np.asarray(r["xf"]).reshape(len(b.si), m).T
            Z = np.asarray(r["zf"]).reshape(len(b.fi), m).T
            X[k + 1 : k + 1 + m, b.si] = XS * S[b.si]
            X[k + 1 : k + 1 + m, b.fi] = Z * S[b.fi]
            return XS[-1], Z[-1]

        chunks = 20
        per = int(math.ceil(n_total / chunks))
        xs, z = xs0 / S[b.si], z0 / S[b.fi]
        k = 0
        while k < n_total:
            m = min(per, n_total - k)
            xs, z = run(k, m, xs, z)
            k += m
            if progress is not None:
                progress(k / n_total, float(t[k]))
        if not np.all(np.isfinite(X)):
            raise SolverError(f"IDAS produced NaN/inf on the order-{self.order} reduction")
        return X, stats

    def _simulate_reference(self, t, xs0, z0, solver):
        from scipy.integrate import solve_ivp

        b = self._b
        c = model.constants(self.params)
        last = {"z": z0}

        def f(_tt, xs):
            z = self.fast_state(xs, guess=last["z"]) if b.fi else np.zeros(0)
            last["z"] = z
            x = np.empty(len(b.names))
            x[b.si], x[b.fi] = xs, z
            return np.asarray(b.f_full(x, self.inputs, c)).ravel()[b.si]

        def jac(_tt, xs):
            x = np.empty(len(b.names))
            x[b.si] = xs
            x[b.fi] = self.fast_state(xs, guess=last["z"]) if b.fi else np.zeros(0)
            return self.jacobian(x)

        sol = solve_ivp(
            f,
            (t[0], t[-1]),
            xs0,
            method="BDF",
            jac=jac,
            t_eval=t,
            rtol=solver.rtol,
            atol=solver.atol * b.S[b.si],
        )
        if sol.status != 0:
            raise SolverError(
                f"reference integrator (SciPy BDF) failed on the reduced model: {sol.message}"
            )
        X = np.empty((t.size, len(b.names)))
        X[:, b.si] = sol.y.T
        zg = z0
        for k in range(t.size):
            zg = self.fast_state(sol.y[:, k], guess=zg) if b.fi else zg
            X[k, b.fi] = zg
        return X


_JAC_CACHE: dict = {}
_IDAS: dict = {}
#: IDAS step budget of one output piece (see :func:`_idas`)
_IDAS_STEPS_PER_PIECE = 20000


class _quiet_stderr:
    """Silence the solver's own messages (SUNDIALS prints its error before CasADi raises;
    lspump reports the failure itself): CasADi's Python interface writes them to
    ``sys.stdout``/``sys.stderr`` (Jupyter, pytest capture), the C library to file descriptor 2
    (a terminal). Library code never prints."""

    def __enter__(self):
        import contextlib
        import io
        import os
        import sys

        self._stack = contextlib.ExitStack()
        self._stack.enter_context(contextlib.redirect_stdout(io.StringIO()))
        self._stack.enter_context(contextlib.redirect_stderr(io.StringIO()))
        try:
            sys.__stderr__.flush() if sys.__stderr__ is not None else None
            self._saved = os.dup(2)
            self._null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(self._null, 2)
        except (OSError, ValueError):
            self._saved = None
        return self

    def __exit__(self, *exc):
        import os

        if self._saved is not None:
            os.dup2(self._saved, 2)
            os.close(self._saved)
            os.close(self._null)
        self._stack.close()
        return False


def _idas(load_model, slow, n_out, dt, rtol, atol, max_steps, max_order):
    import casadi as ca

    key = (load_model, slow, n_out, dt, rtol, atol, max_steps, max_order)
    F = _IDAS.get(key)
    if F is None:
        b = _build(load_model, slow)
        tout = [dt * k for k in range(1, n_out + 1)]
        # algebraic states jump at contacts (a massless actuator meeting its stop): they are
        # kept out of the local error test, as usual for index-1 DAEs with fast variables
        # a step budget per output piece: at a kink of the algebraic equations IDAS can
        # otherwise creep for ever; a piece that exhausts it is halved and retried
        opts = {
            "abstol": atol,
            "reltol": rtol,
            "max_num_steps": int(min(max_steps, _IDAS_STEPS_PER_PIECE)),
            "max_multistep_order": max_order,
            "calc_ic": True,
            "suppress_algebraic": True,
            "newton_scheme": "direct",
            "linear_solver": "qr",
            "show_eval_warnings": False,
            "disable_internal_warnings": True,
        }
        F = ca.integrator("lspump_idas", "idas", b.dae, 0.0, tout, opts)
        if len(_IDAS) > 32:
            _IDAS.clear()
        _IDAS[key] = F
    return F


def singular_perturbation(
    p: Parameters | ParameterSet, order: int | None = None, *, slow=None, u=None
) -> ReducedModel:
    """The singular-perturbation reduction of ``p`` of ``order`` (module table) or with the
    given ``slow`` states (the others quasi-steady).

    Parameters
    ----------
    p : Parameters or ParameterSet
    order : int, optional
        8 (full), 6, 4 or 2 for the motor model; 6, 4, 2 for the test-bed model.
    slow : sequence of str, optional
        Explicit slow states (instead of ``order``).
    u : array_like, optional
        Constant inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default the set's.
    """
    params, name = as_params(p, "singular_perturbation: p")
    names = model.state_names(params)
    if (order is None) == (slow is None):
        raise LspumpError("singular_perturbation: give exactly one of order and slow")
    if slow is not None:
        if isinstance(slow, str):
            slow = [s.strip() for s in slow.split(",") if s.strip()]
        bad = [s for s in slow if s not in names]
        if bad or not slow:
            raise LspumpError(
                f"slow states {bad or slow} are not states of the "
                f"{params.load_model} model ({', '.join(names)})"
            )
        slow = tuple(k for k in names if k in set(slow))
    else:
        assert order is not None
        slow = default_slow_states(params, order)
    if not isinstance(params, Parameters):  # pragma: no cover - as_params guarantees it
        raise LspumpTypeError("singular_perturbation: p must be Parameters")
    fast = tuple(k for k in names if k not in slow)
    return ReducedModel(params, slow, fast, check_inputs(params, u), name)
