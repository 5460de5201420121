"""Many operating points at once: :func:`~lspump.solve.operating_point.trim`'s Newton solve of
the regulating branch run for a whole chunk of designs in lockstep.

Per design this is trim's own algorithm (closed-form start of the upper branch, residual rows
weighted by the Jacobian at the start, damped Newton with step halving in state-scale units,
tolerance 1e-12, acceptance at a scaled residual of 1e-8, trim's classification of the root),
but every CasADi evaluation serves all designs of the chunk in one call of the model mapped
over them, and the linear solves and eigenvalues are batched in NumPy. A design whose solve
does not end at an admissible upper-branch root (no closed-form start, a singular Jacobian,
no convergence, another branch, a root on the wrong side of tank pressure) is handed to
:func:`trim` itself, which tries the other branches and writes its notes. Each design's
iterations depend on its own values only, so the result does not depend on which designs
share the chunk. Designs are grouped by their model key (``p.model_key``); a system built from
components (issue 17) is trimmed by :func:`trim` itself, design by design.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.statics import guess_upper
from ..solve.operating_point import BRANCH_UPPER, OperatingPoint, _classify, trim

__all__ = ["trim_many"]

_TOL, _MAX_ITER, _ACCEPT = 1e-12, 40, 1e-8


@lru_cache(maxsize=8)
def _mapped(load_model: str, n: int):
    m = model.compiled(load_model)
    return m.f.map(n), m.jac_x.map(n)


def _sorted_eigs(ev: np.ndarray) -> np.ndarray:
    return ev[np.lexsort((ev.imag, np.abs(ev.imag)))]  # as trim sorts them


def trim_many(
    params: list[Parameters],
) -> list[tuple[OperatingPoint | None, np.ndarray | None, str | None]]:
    """``[(operating point, exact Jacobian there, None) or (None, None, reason)]`` for each
    design (the reason: :class:`~lspump.errors.NoEquilibriumError` or
    :class:`~lspump.errors.SolverError` text from :func:`trim`).

    Parameters
    ----------
    params : list of Parameters
        The designs (one chunk).
    """
    out: list = [None] * len(params)
    groups: dict = {}
    for i, p in enumerate(params):
        groups.setdefault(p.model_key, []).append(i)
    for lm, idx in groups.items():
        if not isinstance(lm, str):
            # a system built from components: the lockstep start (guess_upper) and the
            # branch classification are the thesis circuits'; trim itself asks the system
            for i in idx:
                out[i] = _fallback(params[i])
            continue
        _solve_group(lm, [params[i] for i in idx], idx, out)
    return out


def _fallback(p: Parameters):
    try:
        op = trim(p)
    except (NoEquilibriumError, SolverError) as e:
        return None, None, str(e)
    return op, op.jacobian(), None


def _solve_group(lm: str, ps: list[Parameters], where: list[int], out: list) -> None:
    starts, keep = [], []
    for j, p in enumerate(ps):
        u = model.default_inputs(p)
        try:
            g, _ = guess_upper(p, u)
        except (ArithmeticError, ValueError):  # trim meets the same and says why
            g = None
        if g is None:
            out[where[j]] = _fallback(p)
        else:
            starts.append((j, g, u, model.constants(p)))
            keep.append(j)
    if not starts:
        return
    N = len(starts)
    n = model.compiled(lm).n_x
    X = np.array([s[1] for s in starts], dtype=float)
    U = np.array([s[2] for s in starts], dtype=float)
    C = np.array([s[3] for s in starts], dtype=float)
    xs = model.state_scale(lm)
    Fm, Jm = _mapped(lm, N)
    Ut, Ct = U.T.copy(), C.T.copy()

    def feval(Xb):
        return np.asarray(Fm(Xb.T, Ut, Ct)).T

    def jeval(Xb):
        return np.asarray(Jm(Xb.T, Ut, Ct)).reshape(n, N, n).transpose(1, 0, 2)

    W = 1.0 / np.maximum(np.abs(jeval(X)) @ xs, 1e-300)  # residual row weights, per design
    F = W * feval(X)
    nrm = np.linalg.norm(F, axis=1)
    done = np.zeros(N, bool)
    failed = np.zeros(N, bool)
    iters = np.zeros(N, int)
    for it in range(1, _MAX_ITER + 1):
        act = ~done & ~failed
        if not act.any():
            break
        Jw = W[:, :, None] * jeval(X) * xs[None, None, :]
        dz = np.zeros((N, n))
        try:
            dz[act] = np.linalg.solve(Jw[act], -F[act][..., None])[..., 0]
        except np.linalg.LinAlgError:  # find the singular ones
            for k in map(int, np.nonzero(act)[0]):
                try:
                    dz[k] = np.linalg.solve(Jw[k], -F[k])
                except np.linalg.LinAlgError:
                    failed[k] = True
            act &= ~failed
        dx = dz * xs
        lam = np.ones(N)
        searching = act.copy()
        Xn, Fn, nn = X.copy(), F.copy(), nrm.copy()
        for _ in range(20):
            if not searching.any():
                break
            Xt = X.copy()
            Xt[searching] = X[searching] + lam[searching, None] * dx[searching]
            Ft = W * feval(Xt)
            nt = np.linalg.norm(Ft, axis=1)
            Xn[searching], Fn[searching], nn[searching] = (
                Xt[searching],
                Ft[searching],
                nt[searching],
            )
            ok = (np.isfinite(nt) & (nt < (1 - 1e-4 * lam) * nrm)) | (nt < _TOL)
            lam = np.where(searching & ~ok, lam * 0.5, lam)
            searching &= ~ok
        X = np.where(act[:, None], Xn, X)
        F = np.where(act[:, None], Fn, F)
        nrm = np.where(act, nn, nrm)
        iters[act] = it
        conv = act & ((nrm < _TOL) | (np.max(np.abs(lam[:, None] * dz), axis=1) < 1e-13))
        done |= conv
    J = jeval(X)
    ok = ~failed & np.all(np.isfinite(X), axis=1) & (nrm <= _ACCEPT)
    ev = np.full((N, n), np.nan, complex)
    if ok.any():
        ev[ok] = np.linalg.eigvals(J[ok])
    for k, (j, _g, u, _c) in enumerate(starts):
        p = ps[j]
        if not ok[k]:
            out[where[j]] = _fallback(p)
            continue
        br, on_stop, problems = _classify(p, X[k])
        if problems or br != BRANCH_UPPER:
            out[where[j]] = _fallback(p)
            continue
        e = _sorted_eigs(ev[k])
        op = OperatingPoint(
            p,
            X[k].copy(),
            u,
            br,
            e,
            bool(np.all(e.real < 0)),
            on_stop,
            float(nrm[k]),
            int(iters[k]),
        )
        out[where[j]] = (op, J[k].copy(), None)
