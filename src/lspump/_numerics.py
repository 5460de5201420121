"""Small numerical kernels shared by several stages (no model knowledge here)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import SolverError


def damped_newton(
    residual: Callable[[np.ndarray], np.ndarray],
    jacobian: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    scale: np.ndarray,
    *,
    tol: float,
    max_iter: int,
    what: str,
) -> tuple[np.ndarray, float, int]:
    """Newton with step halving on a square system, in variables scaled by ``scale``.

    ``residual(x)`` (already row-scaled) and its exact ``jacobian(x)``; a step is halved up to
    20 times until the residual norm decreases. Stops when the norm is below ``tol`` or the
    scaled step below 1e-13. Returns ``(x, residual norm, iterations)``: the caller judges
    convergence from the norm. A singular Jacobian is a :class:`SolverError` naming ``what``.
    """
    x = np.array(x0, dtype=float)
    f = residual(x)
    nrm = float(np.linalg.norm(f))
    for it in range(1, max_iter + 1):
        try:
            dz = np.linalg.solve(jacobian(x) * scale[None, :], -f)
        except np.linalg.LinAlgError:
            raise SolverError(f"{what}: singular Jacobian during Newton") from None
        dx = dz * scale
        lam = 1.0
        for _ in range(20):
            xn = x + lam * dx
            fn = residual(xn)
            nn = float(np.linalg.norm(fn))
            if np.isfinite(nn) and nn < (1 - 1e-4 * lam) * nrm or nn < tol:
                break
            lam *= 0.5
        x, f, nrm = xn, fn, nn
        if nrm < tol or np.max(np.abs(lam * dz)) < 1e-13:
            return x, nrm, it
    return x, nrm, max_iter
