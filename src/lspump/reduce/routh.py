"""Routh-Hurwitz stability conditions of a reduced linear model in closed form (Ch. 8 item 2:
"by reducing the order of the system ... application of Routh-Hurwitz stability criterion
would become easier to implement"; lspump extension).

The model's equations (Eqs. 4-22, :func:`lspump.model.equations.equations`) are built with a
SymPy back end: the chosen parameters are symbols, every other constant its value. The exact
Jacobian J = ∂f/∂x (the state matrix A_sys of the linearisation, Ch. 3.4, Eqs. 23-24) is
differentiated symbolically and taken at the operating point; pressure rows use the unfloored volume balances of Eqs. 4, 8, 10
(the pressure-rise law of Eq. 3 without the floor of docs/model.md, as
:mod:`lspump.reduce.nonlinear` does for quasi-steady pressures). Where a chosen parameter moves
the operating point, the equilibrium values of the states it moves stay symbols ``x2_eq``, ...
(their values come from :func:`~lspump.solve.operating_point.trim` when the formulas are
evaluated); every other equilibrium value is a number. Piecewise parts (metering branch,
stops) are resolved on the branch of the nominal design.

The reduced model is the linear singular perturbation of J (the fast states quasi-steady,
:func:`lspump.reduce.nonlinear.reduced_jacobian`), and its characteristic polynomial is

    P(s) = det [[sI − J_ss, −J_sf], [−J_fs, −J_ff]] = det(−J_ff) · det(sI − J_r),

J_r = J_ss − J_sf J_ff⁻¹ J_fs, computed division-free on the state-scaled matrix (similar,
so the same polynomial): its coefficients b_0 s^n + b_1 s^(n−1) + ... + b_n are closed-form
functions of the parameters. With b_0 > 0 the reduced model is stable iff every entry of the
first column of the Routh array is positive (Routh 1877; Hurwitz 1895): for n = 2
``b1 > 0, b2 > 0``; n = 3 ``b1 > 0, b3 > 0, b1 b2 − b0 b3 > 0``; in general the Hurwitz
determinants Δ_k > 0, the Routh first column being Δ_k / Δ_(k−1).

:meth:`RouthHurwitz.check` compares the verdict with the eigenvalues of the reduced Jacobian
(CasADi's exact Jacobian of the same model, :meth:`~lspump.reduce.nonlinear.ReducedModel.
jacobian`, NumPy's ``eigvals``: an independent path) on a grid of parameter values.

References: Routh, *A Treatise on the Stability of a Given State of Motion* (1877); Hurwitz,
Math. Ann. 46 (1895) 273-284; Ogata, *Modern Control Engineering* (2010) §5-6; Kokotovic,
Khalil & O'Reilly, *Singular Perturbation Methods in Control* (1986) Ch. 2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, from_saved_fields, saved_fields
from ..solve.keys import key_info
from ..solve.operating_point import check_inputs, drift_states, trim
from .nonlinear import default_slow_states, singular_perturbation

__all__ = [
    "RouthHurwitz",
    "RouthCheck",
    "CheckPoint",
    "Boundary",
    "routh_hurwitz",
    "routh_array",
    "routh_first_column",
    "hurwitz_stable",
    "symbolic_jacobian",
]

#: pressure states: (net-flow output of Eq. 4/8/10, chamber volume constant)
_NET = {"x1": ("net_discharge", "V_pd"), "x2": ("net_control", "V_c"), "x3": ("net_load", "V_L")}


# ---------------------------------------------------------------------- the Routh array
def routh_array(coeffs) -> list[list[Any]]:
    """The Routh array of b_0 s^n + b_1 s^(n−1) + ... + b_n (``coeffs`` = [b_0, ..., b_n],
    numbers or SymPy expressions), rows s^n .. s^0, each padded with zeros. The regular
    construction (no ε-substitution): an exact zero in the first column is left as it is.

    References: Routh (1877); Ogata, *Modern Control Engineering* (2010) §5-6.

    Parameters
    ----------
    coeffs : sequence
        ``[b_0, ..., b_n]`` of b_0 s^n + ... + b_n (numbers or SymPy expressions).
    """
    b = list(coeffs)
    n = len(b) - 1
    if n < 1:
        raise LspumpError(f"routh_array: a polynomial of degree >= 1 is needed, got {coeffs!r}")
    w = n // 2 + 1
    r0 = [b[i] for i in range(0, n + 1, 2)] + [0] * w
    r1 = [b[i] for i in range(1, n + 1, 2)] + [0] * w
    rows = [r0[:w], r1[:w]]
    for _ in range(n - 1):
        a, c = rows[-2], rows[-1]
        piv = c[0]
        new = []
        for j in range(w):
            nxt_a = a[j + 1] if j + 1 < w else 0
            nxt_c = c[j + 1] if j + 1 < w else 0
            if _is_zero(piv):
                new.append(0)
            else:
                new.append(_simplify((piv * nxt_a - a[0] * nxt_c) / piv))
        rows.append(new)
    return rows


def _is_zero(v) -> bool:
    try:
        return bool(v == 0)
    except TypeError:  # pragma: no cover - sympy relational
        return False


def _simplify(v):
    if hasattr(v, "free_symbols"):
        import sympy as sp

        return sp.cancel(sp.together(v))
    return v


def routh_first_column(coeffs) -> list[Any]:
    """First column of :func:`routh_array` (n + 1 entries).

    Parameters
    ----------
    coeffs : sequence
        ``[b_0, ..., b_n]`` of b_0 s^n + ... + b_n (numbers or SymPy expressions).
    """
    return [row[0] for row in routh_array(coeffs)]


def hurwitz_stable(coeffs, *, rtol: float = 1e-9) -> bool | None:
    """Routh-Hurwitz verdict for numeric coefficients [b_0, ..., b_n]: ``True`` if every root
    has Re < 0, ``False`` if some has Re > 0, ``None`` on the boundary (a first-column entry
    within ``rtol`` of zero relative to the scaled coefficients). The polynomial is made monic
    and frequency-scaled (s = ω₀ σ, ω₀ = |b_n/b_0|^(1/n)) first, so that coefficients spanning
    many decades keep their precision.

    Parameters
    ----------
    coeffs : sequence of float
        ``[b_0, ..., b_n]``, b_0 != 0.
    rtol : float
        Relative threshold of a zero first-column entry [-], > 0.
    """
    b = np.asarray(coeffs, dtype=float)
    if b.ndim != 1 or b.size < 2 or not np.all(np.isfinite(b)) or b[0] == 0:
        raise LspumpError(f"hurwitz_stable: need finite coefficients with b_0 != 0, got {coeffs!r}")
    b = b / b[0]
    n = b.size - 1
    w0 = abs(b[-1]) ** (1.0 / n) if b[-1] != 0 else 1.0
    b = b / w0 ** np.arange(n + 1)
    scale = max(1.0, float(np.max(np.abs(b))))
    if np.any(b < -rtol * scale):
        return False  # a negative coefficient: some root has Re > 0
    col, hit = _numeric_first_column(b, rtol * scale)
    if any(c < 0 for c in col):
        return False  # a sign change in the first column (ε-rule for zeros)
    if hit or np.any(np.abs(b) <= rtol * scale):
        return None  # roots on the imaginary axis
    return True


def _numeric_first_column(b: np.ndarray, eps: float) -> tuple[list[float], bool]:
    """``(column, hit)``: first column of the Routh array of monic numeric coefficients, an
    entry within ``eps`` of zero replaced by +``eps`` (the ε-rule) and a zero row by the
    derivative of its auxiliary polynomial; ``hit`` tells that either happened."""
    n = b.size - 1
    w = n // 2 + 1
    r0 = list(b[0::2]) + [0.0] * (w - len(b[0::2]))
    r1 = list(b[1::2]) + [0.0] * (w - len(b[1::2]))
    rows = [r0, r1]
    col, hit = [], False
    for k in range(n + 1):
        if k >= 2:
            a, c = rows[-2], rows[-1]
            rows.append(
                [
                    (
                        c[0] * (a[j + 1] if j + 1 < w else 0.0)
                        - a[0] * (c[j + 1] if j + 1 < w else 0.0)
                    )
                    / c[0]
                    for j in range(w)
                ]
            )
        row = rows[k]
        if abs(row[0]) <= eps:
            if all(abs(v) <= eps for v in row) and k < n:
                # a zero row: the auxiliary polynomial's derivative replaces it (roots
                # symmetric about the origin, on the axis at best)
                deg = n - k + 1
                prev = rows[k - 1]
                rows[k] = [prev[j] * (deg - 2 * j) for j in range(w)]
                hit = True
                if abs(rows[k][0]) <= eps:
                    rows[k][0] = eps
            else:
                rows[k][0] = eps
                hit = True
        col.append(rows[k][0])
    return col, hit


# ---------------------------------------------------------------------- symbolic model
def _sym_ops():
    import sympy as sp

    def where(c, a, b):
        if isinstance(c, (bool, np.bool_)) or c in (sp.true, sp.false):
            return a if bool(c) else b
        return sp.Piecewise((a, c), (b, True))

    return SimpleNamespace(
        sqrt=sp.sqrt,
        atan=sp.atan,
        where=where,
        fmax=sp.Max,
        fmin=sp.Min,
        log1p=lambda z: sp.log(1 + z),
        exp=sp.exp,
        fabs=sp.Abs,
    )


def _symbolic_constants(params: Parameters, syms: dict) -> list:
    """The constants of :func:`lspump.model.equations.constants` with the parameters in
    ``syms`` ({key: SymPy symbol}) as symbols, in :data:`CONSTANT_NAMES` order; checked
    against the numeric constants at the nominal values and at a perturbed point."""
    import sympy as sp

    def P(k):
        return syms[k] if k in syms else getattr(params, k)

    pi = sp.pi
    m_act = P("m_1") + P("m_2")
    A_A = pi * P("d") ** 2 / 4
    x_null = P("margin") * A_A / P("k_spool") - P("x_p")
    d = {
        "beta": P("beta"),
        "V_pd": P("V_pd"),
        "V_c": P("V_c"),
        "V_L": P("V_L"),
        "V_d": P("V_d"),
        "alpha_max": P("alpha_max"),
        "C_d": P("C_d"),
        "s2r": sp.sqrt(2 / sp.sympify(P("rho"))),
        "A_bias": P("area_factor_bias") * pi * P("d_bias") ** 2 / 4,
        "A_control": P("area_factor_control") * pi * P("d_control") ** 2 / 4,
        "A_A": A_A,
        "pid": pi * P("d"),
        "K_SVA": P("K_SVA"),
        "P_tank": P("P_tank"),
        "dp_lam": P("dp_laminar"),
        "K_ff": 2 * P("C_d") ** 2 * pi * P("d") * sp.cos(P("theta")) / P("C_c"),
        "x_p": P("x_p"),
        "x_null": x_null,
        "k_spool": P("k_spool"),
        "K_SV": P("K_SV"),
        "m_spool": P("m_spool"),
        "y_p": P("y_p"),
        "k_1": P("k_1"),
        "K_AG": P("K_AG"),
        "m_act": m_act,
        "L": P("L"),
        "y_max": P("y_max"),
        "Ci_per_w2": P("N") * P("M_p") * P("r") ** 2 / 2,
        "C_p": P("N") * P("A_p") * P("r") * P("gamma") / (2 * pi),
        "V_m": P("V_m"),
        "b_m": P("b_m"),
        "J_m": P("J_m"),
        "x4_min": x_null - P("spool_travel"),
        "x4_max": x_null + P("spool_travel"),
        "k_ss": P("k_stop_spool"),
        "c_ss": 2 * P("zeta_stop") * sp.sqrt(P("k_stop_spool") * P("m_spool")),
        "k_sa": P("k_stop_actuator"),
        "c_sa": 2 * P("zeta_stop") * sp.sqrt(P("k_stop_actuator") * m_act),
        "band": P("p_floor_band"),
        "droop": P("ls_droop"),
        "droop_knee": P("ls_droop_knee"),
        "droop_width": P("ls_droop_width"),
    }
    d.update(model.extension_constants({k: P(k) for k in model.EXTENSION_PARAMETERS}, None))
    missing = [k for k in model.CONSTANT_NAMES if k not in d]
    if missing:  # pragma: no cover - guards a change of the model's constants
        raise RuntimeError(f"lspump.reduce.routh does not know the model constants {missing}")
    out = [d[k] for k in model.CONSTANT_NAMES]
    # the check: at the nominal values and at +10 % of every symbol
    for f in (1.0, 1.1):
        vals = {
            k: (_value(params, k) * f if _value(params, k) != 0 else 1e-3 * (f - 1.0)) for k in syms
        }
        try:
            ref = model.constants(params.replace(**vals))
        except LspumpError:
            continue
        num = np.array(
            [float(sp.sympify(e).subs({syms[k]: v for k, v in vals.items()})) for e in out]
        )
        bad = ~np.isclose(num, ref[: len(out)], rtol=1e-12, atol=0.0)
        if bad.any():  # pragma: no cover - guards a change of the model's constants
            raise RuntimeError(
                f"lspump.reduce.routh: symbolic constants "
                f"{[model.CONSTANT_NAMES[i] for i in np.nonzero(bad)[0]]} differ "
                f"from lspump.model.equations.constants"
            )
    # a system's component constants (COMPONENT.KEY) follow as numbers: they are the
    # component's values as given (docs/components.md), never a function of the thesis's fields
    # (a component key among the symbols is its own constant: the symbol itself)
    tail = params.system.constant_names[len(out) :]
    given = model.constants(params)[len(out) :]
    return out + [syms[k] if k in syms else sp.Float(float(v), 17) for k, v in zip(tail, given)]


def _value(params: Parameters, key: str) -> float:
    """The SI value of a Parameters field or of a component's ``COMPONENT.KEY``."""
    if "." in key:
        return params.circuit.values()[key]
    return getattr(params, key)


def _resolve(expr, nominal: dict):
    """Replace every Piecewise / Max / Min / Abs / Heaviside / sign by its branch at the
    ``nominal`` values (bottom-up)."""
    import sympy as sp

    def val(e):
        return complex(sp.N(e.subs(nominal))).real

    def rep(e):
        if isinstance(e, sp.Piecewise):
            for ex, cond in e.args:
                c = cond.subs(nominal) if hasattr(cond, "subs") else cond
                if bool(c):
                    return ex
            return e.args[-1][0]  # pragma: no cover
        if isinstance(e, sp.Max):
            return max(e.args, key=val)
        if isinstance(e, sp.Min):
            return min(e.args, key=val)
        if isinstance(e, sp.Abs):
            a = e.args[0]
            return a if val(a) >= 0 else -a
        if isinstance(e, sp.Heaviside):
            return sp.Integer(1) if val(e.args[0]) > 0 else sp.Integer(0)
        if isinstance(e, sp.sign):
            v = val(e.args[0])
            return sp.Integer(1) if v > 0 else (sp.Integer(-1) if v < 0 else sp.Integer(0))
        return e

    kinds = (sp.Piecewise, sp.Max, sp.Min, sp.Abs, sp.Heaviside, sp.sign)
    for _ in range(20):
        if not expr.has(*kinds):
            return expr
        expr = expr.replace(lambda e: isinstance(e, kinds), rep)
    return expr  # pragma: no cover


def _moving_states(params: Parameters, keys, x0: np.ndarray, u) -> list[str]:
    """States whose equilibrium value changes when any of ``keys`` is perturbed by 1 %."""
    names = model.state_names(params)
    S = model.state_scale(params)
    moving: set[str] = set()
    for k in keys:
        v = _value(params, k)
        v1 = v * 1.01 if v != 0 else 1e-3 * max(abs(v), 1.0)
        try:
            x1 = trim(params.replace(**{k: v1}), u).state
        except LspumpError:
            continue
        for i, n in enumerate(names):
            if abs(x1[i] - x0[i]) > 1e-9 * (abs(x0[i]) + S[i]):
                moving.add(n)
    return [n for n in names if n in moving]


def symbolic_jacobian(p: Parameters | ParameterSet, keys, *, u=None):
    """``(J, syms, eq_syms, x_eq, nominal)``: the state-scaled Jacobian (SymPy Matrix, entries
    [1/s]) of the model at its operating point with the parameters ``keys`` as symbols and the
    equilibrium values of the states they move as symbols ``<state>_eq`` (module docstring).

    Parameters
    ----------
    p : Parameters or ParameterSet
    keys : sequence of str
        Numeric parameter keys (SI).
    u : array_like, optional
        Inputs (A_o [m²], omega_p [rad/s], p_load [Pa]); default the set's.
    """
    import sympy as sp

    params, _ = as_params(p, "symbolic_jacobian: p")
    u = check_inputs(params, u)
    keys = list(keys)
    for k in keys:
        f = key_info(params, k)  # a Parameters field or COMPONENT.KEY of the system
        if f.check != "number":
            raise LspumpError(f"symbols: {k} is not a numeric parameter")
    names = model.state_names(params)
    op = trim(params, u)
    x0 = op.state
    syms = {k: sp.Symbol(k, real=True) for k in keys}
    xs = [sp.Symbol(n, real=True) for n in names]
    c = _symbolic_constants(params, syms)
    rates, outs = model.equations(xs, [float(v) for v in u], c, _sym_ops(), params.model_key)
    cidx = {k: j for j, k in enumerate(params.system.constant_names)}
    rows = []
    for i, n in enumerate(names):
        net = _NET.get(n)
        if net is not None and net[0] in outs:
            rows.append(c[cidx["beta"]] / c[cidx[net[1]]] * outs[net[0]])  # Eqs. 3-4, 8, 10
        else:
            rows.append(rates[i])
    moving = _moving_states(params, keys, x0, u)
    eq_syms = {n: sp.Symbol(f"{n}_eq", real=True) for n in moving}
    subs_x = {
        xs[i]: (eq_syms[n] if n in eq_syms else sp.Float(x0[i], 17)) for i, n in enumerate(names)
    }
    nominal = {
        **{syms[k]: sp.Float(_value(params, k), 17) for k in keys},
        **{eq_syms[n]: sp.Float(x0[names.index(n)], 17) for n in moving},
    }
    S = model.state_scale(params)
    n_x = len(names)
    J = sp.zeros(n_x, n_x)
    for i in range(n_x):
        for j in range(n_x):
            e = sp.diff(rows[i], xs[j])
            if e == 0:
                continue
            e = _resolve(e.subs(subs_x), nominal) * sp.Rational(S[j] / S[i])
            # exact binary rationals: the determinant below then cancels exactly (floating
            # point Berkowitz leaves round-off in the coefficients of vanishing powers)
            J[i, j] = e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})
    if op.fixed:  # drift states (a cylinder's position) are parameters: no row, no column
        keep = [i for i, n in enumerate(names) if n not in op.fixed]
        J = J.extract(keep, keep)
    if not params.system.is_thesis:
        free = J.free_symbols
        unused = [k for k in keys if syms[k] not in free and not moving]
        if unused:
            raise LspumpError(
                f"routh: {', '.join(unused)} does not enter this system's equations (its "
                "component has its own value: give that COMPONENT.KEY as the symbol); give a "
                "key the system uses, or use lspump rlocus --vary"
            )
    return J, syms, eq_syms, x0, nominal


# ---------------------------------------------------------------------- records
def _opt_bool(v) -> bool | None:
    return None if v is None else bool(v)


def _opt_float(v) -> float | None:
    return None if v is None else float(v)


@dataclass(frozen=True)
class CheckPoint:
    """One point of :meth:`RouthHurwitz.run_check`: the symbols' ``values`` [SI], the
    Routh-Hurwitz verdict, the largest eigenvalue real part ``max_real`` [rad/s] and its
    verdict, whether they ``agree`` (``None`` on the boundary), the relative distance
    ``root_error`` of the roots of P(s) from the eigenvalues and whether the point is on the
    nominal design's ``nominal_branch``. Without an equilibrium every entry but ``values``
    is ``None``."""

    values: dict[str, float]
    routh_stable: bool | None = None
    max_real: float | None = None
    eigen_stable: bool | None = None
    agree: bool | None = None
    root_error: float | None = None
    nominal_branch: bool | None = None

    def to_dict(self) -> dict:
        """One ``check.points`` entry of ``lspump routh --json``."""
        return {
            "values": dict(self.values),
            "routh_stable": self.routh_stable,
            "max_real": self.max_real,
            "eigen_stable": self.eigen_stable,
            "agree": self.agree,
            "root_error": self.root_error,
            "nominal_branch": self.nominal_branch,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "CheckPoint":
        """The inverse of :meth:`to_dict` (a ``null`` root error of a point with an
        equilibrium is the infinite one of root sets of different sizes)."""
        has_eq = d["max_real"] is not None
        err = d["root_error"]
        return cls(
            {str(k): float(v) for k, v in d["values"].items()},
            _opt_bool(d["routh_stable"]),
            _opt_float(d["max_real"]),
            _opt_bool(d["eigen_stable"]),
            _opt_bool(d["agree"]),
            (math.inf if err is None else float(err)) if has_eq else _opt_float(err),
            _opt_bool(d["nominal_branch"]),
        )


@dataclass(frozen=True)
class RouthCheck:
    """The grid check of :meth:`RouthHurwitz.run_check`: its :class:`CheckPoint`\\ s, the
    counts (``agree``, ``disagree``, ``boundary``, ``no_equilibrium``, ``off_branch`` of
    ``n_points``), ``max_root_error`` over the points on the nominal branch and the ``grid``
    of every symbol [SI]."""

    points: tuple[CheckPoint, ...]
    agree: int
    disagree: int
    boundary: int
    no_equilibrium: int
    off_branch: int
    max_root_error: float
    grid: dict[str, tuple[float, ...]]

    @property
    def n_points(self) -> int:
        return len(self.points)

    def to_dict(self) -> dict:
        """The ``check`` object of ``lspump routh --json``."""
        return {
            "points": [p.to_dict() for p in self.points],
            "n_points": self.n_points,
            "agree": self.agree,
            "disagree": self.disagree,
            "boundary": self.boundary,
            "no_equilibrium": self.no_equilibrium,
            "off_branch": self.off_branch,
            "max_root_error": self.max_root_error,
            "grid": {k: list(g) for k, g in self.grid.items()},
        }

    @classmethod
    def from_dict(cls, d: dict) -> "RouthCheck":
        """The inverse of :meth:`to_dict`."""
        return cls(
            tuple(CheckPoint.from_dict(p) for p in d["points"]),
            int(d["agree"]),
            int(d["disagree"]),
            int(d["boundary"]),
            int(d["no_equilibrium"]),
            int(d["off_branch"]),
            float(d["max_root_error"]),
            {str(k): tuple(float(v) for v in g) for k, g in d["grid"].items()},
        )


@dataclass(frozen=True)
class Boundary:
    """A change of the Routh-Hurwitz verdict along one symbol (:meth:`RouthHurwitz.
    boundaries`): the symbol's ``value`` [SI] and the ``direction`` ("stabilising" or
    "destabilising" with increasing value)."""

    value: float
    direction: str

    def to_dict(self) -> dict:
        return {"value": self.value, "direction": self.direction}

    @classmethod
    def from_dict(cls, d: dict) -> "Boundary":
        return cls(float(d["value"]), str(d["direction"]))


def _exact(e) -> str:
    """A SymPy expression as the exact text :func:`_expression` reads back."""
    import sympy as sp

    return sp.srepr(e)


#: the names an exact expression text (``sympy.srepr`` of the coefficients) may call: a
#: document is data, never code (SymPy's parser evaluates what it reads)
_SREPR_NAMES = frozenset(
    "Add Mul Pow Symbol Integer Rational Float Half One Zero NegativeOne real True False "
    "precision pi E Exp1 exp log Abs sign sin cos tan asin acos atan atan2 sinh cosh tanh "
    "Max Min Heaviside Piecewise ExprCondPair StrictGreaterThan StrictLessThan GreaterThan "
    "LessThan BooleanTrue BooleanFalse Infinity NegativeInfinity NaN ImaginaryUnit".split()
)


def _expression(text, what: str):
    import re

    import sympy as sp

    if not isinstance(text, str):
        raise LspumpError(f"RouthHurwitz document: {what} must be a SymPy text, got {text!r}")
    unquoted = re.sub(r"'[A-Za-z0-9_.+\-]*'", "''", text)
    bad = sorted(set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", unquoted)) - _SREPR_NAMES)
    if bad or not re.fullmatch(r"[A-Za-z0-9_'(),=.+\- ]*", unquoted):
        raise LspumpError(
            f"RouthHurwitz document: {what} is not an exact expression text (sympy.srepr of "
            f"numbers and symbols){': unexpected ' + ', '.join(bad[:5]) if bad else ''}"
        )
    try:
        return sp.sympify(text)
    except (sp.SympifyError, SyntaxError, TypeError, ValueError) as e:
        raise LspumpError(
            f"RouthHurwitz document: {what} is not a SymPy expression ({e})"
        ) from None


# ---------------------------------------------------------------------- the result
@dataclass
class RouthHurwitz(Result):
    """Closed-form Routh-Hurwitz conditions of a reduced linear model.

    Attributes
    ----------
    parameter_set : str
    symbols : tuple of str
        The parameter keys kept as symbols (SI units).
    equilibrium_symbols : tuple of str
        States whose equilibrium value moves with them, kept as symbols ``<state>_eq`` [SI].
    order : int
    slow : tuple of str
        States of the reduced model (the others quasi-steady).
    coefficients : list
        SymPy expressions b_0 .. b_n of P(s) = Σ b_k s^(n−k), sign chosen so that b_0 > 0 at
        the nominal design: exact polynomials in the entries ``J_<row>_<col>`` of the
        state-scaled Jacobian [1/s] that depend on the symbols (the other entries numbers).
    entries : dict
        ``{"J_<row>_<col>": SymPy expression}``: those entries as closed-form functions of
        the symbols (and of the equilibrium symbols).
    first_column : list
        Routh array first column in terms of the coefficient symbols ``b0 .. bn``.
    nominal : dict
        Nominal values of the symbols [SI].
    check : RouthCheck or None
        Result of :meth:`run_check` (``None`` until run).
    """

    parameter_set: str
    symbols: tuple
    equilibrium_symbols: tuple
    order: int
    slow: tuple
    coefficients: list
    first_column: list
    nominal: dict
    entries: dict
    params: Parameters = field(repr=False)
    inputs: np.ndarray = field(repr=False)
    check: RouthCheck | None = None

    # -------------------------------------------------------------- evaluation
    @property
    def _sym(self):
        import sympy as sp

        return [sp.Symbol(k, real=True) for k in self.symbols] + [
            sp.Symbol(f"{n}_eq", real=True) for n in self.equilibrium_symbols
        ]

    def _fn(self):
        import sympy as sp

        fn = getattr(self, "_lambda", None)
        if fn is None:
            hs = [sp.Symbol(h, real=True) for h in self.entries]
            f_entries = sp.lambdify(self._sym, list(self.entries.values()), "math")
            f_coeffs = sp.lambdify(hs, self.coefficients, "math")
            fn = (f_entries, f_coeffs)
            self._lambda = fn
        return fn

    def entries_at(self, values: dict | None = None, x_eq=None) -> dict:
        """The symbolic Jacobian entries [1/s] evaluated at ``values`` and ``x_eq``.

        Parameters
        ----------
        values : dict, optional
            ``{key: value}`` of the parameter symbols [SI units of each key]; default nominal.
        x_eq : array_like, optional
            Equilibrium state of the reduced model [SI]; default trimmed at ``values``.
        """
        f_entries, _ = self._fn()
        vals = f_entries(*self._args(values, x_eq))
        return {h: float(v) for h, v in zip(self.entries, vals)}

    def _args(self, values, x_eq):
        values = self._values(values)
        if self.equilibrium_symbols and x_eq is None:
            x_eq = trim(self.params.replace(**values), self.inputs).state
        names = model.state_names(self.params)
        return [values[k] for k in self.symbols] + [
            float(x_eq[names.index(n)]) for n in self.equilibrium_symbols
        ]

    def coefficients_at(self, values: dict | None = None, x_eq=None) -> np.ndarray:
        """Numeric b_0..b_n at parameter ``values`` ({key: SI value}, default nominal) and
        equilibrium state ``x_eq`` [SI] (default: trimmed at those values).

        Parameters
        ----------
        values : dict, optional
            ``{key: value}`` of the parameter symbols [SI units of each key]; default nominal.
        x_eq : array_like, optional
            Equilibrium state of the reduced model [SI]; default trimmed at ``values``.
        """
        f_entries, f_coeffs = self._fn()
        e = f_entries(*self._args(values, x_eq))
        return np.array([float(v) for v in f_coeffs(*e)], dtype=float)

    def coefficients_in_parameters(self) -> list | None:
        """b_0 .. b_n with the entries substituted and expanded: polynomials in the symbols
        when no equilibrium value moves with them (``None`` otherwise: the two-level form
        :attr:`coefficients` + :attr:`entries` is the closed form then)."""
        import sympy as sp

        if self.equilibrium_symbols:
            return None
        sub = {sp.Symbol(h, real=True): e for h, e in self.entries.items()}
        return [sp.expand(c.xreplace(sub)) for c in self.coefficients]

    def _values(self, values):
        out = {k: float(self.nominal[k]) for k in self.symbols}
        for k, v in (values or {}).items():
            if k not in out:
                raise LspumpError(f"routh: {k} is not one of the symbols {', '.join(self.symbols)}")
            out[k] = float(v)
        return out

    def stable_at(self, values: dict | None = None) -> bool | None:
        """The Routh-Hurwitz verdict at ``values`` (:func:`hurwitz_stable`).

        Parameters
        ----------
        values : dict, optional
            ``{key: value}`` of the parameter symbols [SI units of each key]; default nominal.
        """
        return hurwitz_stable(self.coefficients_at(values))

    @property
    def polynomial(self) -> str:
        """P(s) with the coefficients to 6 significant digits."""
        import sympy as sp

        s = sp.Symbol("s")
        n = self.order
        return str(sum(sp.N(b, 6) * s ** (n - k) for k, b in enumerate(self.coefficients)))

    def conditions(self) -> list[str]:
        """The stability conditions as formulas: b_0 > 0 and each Routh first-column entry
        > 0, in the coefficients ``b0..bn``; for order <= 3 also expanded in the parameters."""
        return [f"{c} > 0" for c in self.first_column]

    def conditions_in_parameters(self, max_chars: int = 6000) -> list[str] | None:
        """The conditions with the coefficients substituted in the parameters (numbers to 6
        digits; only without equilibrium symbols, :meth:`coefficients_in_parameters`), or
        ``None`` when there is no such form or a formula would be longer than ``max_chars``.
        Each first-column entry's denominator is a product of earlier entries (positive under
        the earlier conditions), so its numerator's sign is the condition.

        Parameters
        ----------
        max_chars : int
            Longest formula returned [characters], >= 1.
        """
        import sympy as sp

        cp = self.coefficients_in_parameters()
        if cp is None:
            return None
        bs = sp.symbols(f"b0:{self.order + 1}")
        sub = dict(zip(bs, cp))
        out = []
        for c in self.first_column:
            num, _ = sp.fraction(sp.together(c))
            e = sp.N(sp.expand(num.subs(sub)), 6)
            text = f"{e} > 0"
            if len(text) > max_chars:
                return None
            out.append(text)
        return out

    def boundaries(self, key: str, values, *, rtol: float = 1e-10) -> list[Boundary]:
        """Stability boundaries along one symbol: every change of the Routh-Hurwitz verdict
        between consecutive ``values`` [SI] (the other symbols nominal), refined by bisection
        on the verdict to ``rtol``. Returns :class:`Boundary` records (value, "stabilising" /
        "destabilising" with increasing value).

        Parameters
        ----------
        key : str
            One of the result's parameter symbols.
        values : array_like
            Increasing values of ``key`` scanned for verdict changes [SI units of ``key``].
        rtol : float
            Relative tolerance of the bisection on each boundary [-], > 0.
        """
        if key not in self.symbols:
            raise LspumpError(f"routh: {key} is not one of the symbols {', '.join(self.symbols)}")
        vs = np.asarray(values, float)
        verdict = [self.stable_at({key: float(v)}) for v in vs]
        out = []
        for a, b, va, vb in zip(vs[:-1], vs[1:], verdict[:-1], verdict[1:]):
            if va is None or vb is None or va == vb:
                continue
            lo, hi = float(a), float(b)
            while abs(hi - lo) > rtol * max(abs(lo), abs(hi), 1e-300):
                mid = 0.5 * (lo + hi)
                vm = self.stable_at({key: mid})
                if vm == va:
                    lo = mid
                else:
                    hi = mid
            out.append(Boundary(0.5 * (lo + hi), "stabilising" if vb else "destabilising"))
        return out

    # -------------------------------------------------------------- the grid check
    def run_check(
        self, values: dict | None = None, *, n: int = 9, progress=None, boundary_rtol: float = 1e-6
    ) -> RouthCheck:
        """Compare the Routh-Hurwitz verdict with the reduced model's eigenvalues on a grid.

        Parameters
        ----------
        values : dict, optional
            ``{key: sequence of SI values}`` per symbol; default ``n`` values from 0.25x to 4x
            the nominal (log-spaced; 0 .. 1 linear for a nominal 0).
        n : int
            Values per symbol for the default grid.
        progress : callable, optional
            ``progress(fraction)`` as the grid points are evaluated.
        boundary_rtol : float
            A point whose largest eigenvalue real part is within ``boundary_rtol`` · |λ| of 0
            is *on the boundary* and not counted as agreement or disagreement.

        Returns
        -------
        RouthCheck
            ``points`` (per point: ``values``, ``routh_stable``, ``max_real`` [rad/s],
            ``eigen_stable``, ``agree``, ``root_error``, ``nominal_branch``), ``agree``,
            ``disagree``, ``boundary``, ``no_equilibrium``, ``n_points``, ``off_branch``
            (points where a piecewise part of the model is on another branch than at the
            nominal design, so the closed form does not describe them: its roots differ from
            the eigenvalues by more than 1e-6), ``max_root_error`` (largest relative distance
            between the roots of P(s) and the eigenvalues, over the points on the nominal
            branch).
        """
        import itertools

        grids = {}
        for k in self.symbols:
            if values is not None and k in values:
                g = np.atleast_1d(np.asarray(values[k], float))
            else:
                v0 = float(self.nominal[k])
                g = np.geomspace(0.25 * v0, 4 * v0, n) if v0 > 0 else np.linspace(0, 1, n)
            grids[k] = g
        combos = list(itertools.product(*[grids[k] for k in self.symbols]))
        pts: list[CheckPoint] = []
        counts = {"agree": 0, "disagree": 0, "boundary": 0, "no_equilibrium": 0, "off_branch": 0}
        max_root_err = 0.0
        for i, combo in enumerate(combos):
            vals = dict(zip(self.symbols, (float(v) for v in combo)))
            try:
                pv = self.params.replace(**vals)
                # a drift state (a cylinder's position) stays integrated in the reduction and
                # is left out of its eigenvalues, as of the closed form (a parameter there)
                drift = drift_states(pv)
                red = singular_perturbation(
                    pv,
                    slow=tuple(self.slow) + tuple(d for d in drift if d not in self.slow),
                    u=self.inputs,
                )
                x_eq = red._op.state
                keep = [i for i, n in enumerate(red.slow) if n not in drift]
                lam = np.linalg.eigvals(red.jacobian()[np.ix_(keep, keep)])
            except LspumpError:
                counts["no_equilibrium"] += 1
                pts.append(CheckPoint(vals))
                continue
            b = self.coefficients_at(vals, x_eq)
            verdict = hurwitz_stable(b)
            roots = np.roots(b)
            err = _root_distance(roots, lam)
            if err < 1e-6:
                max_root_err = max(max_root_err, err)
            mr = float(np.max(lam.real))
            on_boundary = (
                abs(mr) <= boundary_rtol * max(float(np.max(np.abs(lam))), 1.0) or verdict is None
            )
            eig_st = bool(mr < 0)
            if on_boundary:
                counts["boundary"] += 1
                agree = None
            else:
                agree = bool(verdict == eig_st)
                counts["agree" if agree else "disagree"] += 1
            # the closed form holds on the nominal design's branch of every piecewise part
            # (metering edge, stops); elsewhere its roots leave the eigenvalues
            on_branch = bool(err < 1e-6)
            if not on_branch:
                counts["off_branch"] += 1
            pts.append(CheckPoint(vals, verdict, mr, eig_st, agree, err, on_branch))
            if progress is not None:
                progress((i + 1) / len(combos))
        self.check = RouthCheck(
            tuple(pts),
            counts["agree"],
            counts["disagree"],
            counts["boundary"],
            counts["no_equilibrium"],
            counts["off_branch"],
            max_root_err,
            {k: tuple(float(v) for v in g) for k, g in grids.items()},
        )
        return self.check

    # -------------------------------------------------------------- protocol
    def to_dict(self) -> dict:
        """The ``lspump routh --json`` document (docs/future-work.md), with the exact
        expressions (``symbolic``: ``sympy.srepr`` texts) and the saved ``fields``
        (parameters, inputs) that :meth:`from_dict` rebuilds the result from."""
        import sympy as sp

        nominal_b = self.coefficients_at()
        cpar = self.coefficients_in_parameters()
        chk = self.check.to_dict() if self.check else None
        return {
            "parameter_set": self.parameter_set,
            "order": self.order,
            "slow": list(self.slow),
            "symbols": list(self.symbols),
            "equilibrium_symbols": [f"{n}_eq" for n in self.equilibrium_symbols],
            "nominal": {k: float(v) for k, v in self.nominal.items()},
            "polynomial": self.polynomial,
            "coefficients": [str(sp.N(b, 6)) for b in self.coefficients],
            "entries": {h: str(sp.N(e, 6)) for h, e in self.entries.items()},
            "entries_nominal": self.entries_at(),
            "coefficients_in_parameters": None if cpar is None else [str(sp.N(b, 6)) for b in cpar],
            "coefficients_nominal": [float(v) for v in nominal_b],
            "routh_first_column": [str(c) for c in self.first_column],
            "conditions": self.conditions(),
            "conditions_in_parameters": self.conditions_in_parameters(),
            "stable_nominal": hurwitz_stable(nominal_b),
            "check": chk,
            "symbolic": {
                "coefficients": [_exact(b) for b in self.coefficients],
                "first_column": [_exact(c) for c in self.first_column],
                "entries": {h: _exact(e) for h, e in self.entries.items()},
            },
            **saved_fields(self, skip=("coefficients", "first_column", "entries", "check")),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "RouthHurwitz":
        """The result from its :meth:`to_dict` document."""
        sym = d.get("symbolic")
        if not isinstance(sym, dict):
            raise LspumpError(
                "RouthHurwitz document without its exact expressions ('symbolic'): written "
                "by an older lspump"
            )
        chk = d.get("check")
        return from_saved_fields(
            cls,
            d,
            coefficients=[
                _expression(t, f"coefficient b{k}") for k, t in enumerate(sym["coefficients"])
            ],
            first_column=[
                _expression(t, f"first-column entry {k}") for k, t in enumerate(sym["first_column"])
            ],
            entries={str(h): _expression(t, h) for h, t in sym["entries"].items()},
            check=None if chk is None else RouthCheck.from_dict(chk),
        )

    def summary(self) -> str:
        import sympy as sp

        lines = [
            f"Routh-Hurwitz on the order-{self.order} reduction of "
            f"{self.parameter_set or 'the design'} (slow states {', '.join(self.slow)}), "
            f"symbols {', '.join(self.symbols)}"
            + (
                f"; equilibrium symbols {', '.join(n + '_eq' for n in self.equilibrium_symbols)}"
                if self.equilibrium_symbols
                else ""
            )
        ]
        lines.append(
            f"  P(s) = sum b_k s^({self.order}-k) = det(-J_ff) det(sI - J_r), "
            f"state-scaled Jacobian entries J_<row>_<col> [1/s]:"
        )
        cpar = self.coefficients_in_parameters()
        for k, b in enumerate(self.coefficients if cpar is None else cpar):
            lines.append(f"    b{k} = {_short(sp.N(b, 6))}")
        if cpar is None:
            for h, e in self.entries.items():
                lines.append(f"    {h} = {_short(sp.N(e, 6))}")
        lines.append("  stable iff: " + ", ".join(self.conditions()))
        cp = self.conditions_in_parameters(max_chars=400)
        if cp is not None:
            lines.append("  in the parameters: " + "; ".join(cp))
        v = self.stable_at()
        lines.append(
            f"  nominal design: {'stable' if v else 'unstable' if v is False else 'on the boundary'}"
        )
        if self.check:
            c = self.check
            lines.append(
                f"  grid check against eigenvalues: {c.agree} of {c.n_points} "
                f"agree, {c.disagree} disagree, {c.boundary} on the boundary, "
                f"{c.no_equilibrium} without equilibrium, {c.off_branch} off the "
                f"nominal branch; roots of P(s) vs "
                f"eigenvalues {c.max_root_error:.2e} relative"
            )
        return "\n".join(lines)

    def to_frame(self):
        """The grid check, one row per point."""
        import pandas as pd

        rows = []
        for p in self.check.points if self.check else ():
            rows.append(
                {
                    **p.values,
                    "routh_stable": p.routh_stable,
                    "max_real [rad/s]": p.max_real,
                    "eigen_stable": p.eigen_stable,
                    "agree": p.agree,
                    "root_error": p.root_error,
                }
            )
        return pd.DataFrame(rows)

    def plot(self):
        """The grid check: max Re λ against the Routh-Hurwitz verdict (without a check
        yet, the default one is run for the figure, on a copy: the result is not changed)."""
        from ..plotting.reduce import plot_routh_check

        if not self.check:
            done = dataclasses.replace(self)
            done.run_check()
            return plot_routh_check(done)
        return plot_routh_check(self)


def _short(e, n: int = 300) -> str:
    t = str(e)
    return t if len(t) <= n else t[:n] + f" ... ({len(t)} characters, see to_dict())"


def _root_distance(roots: np.ndarray, lam: np.ndarray) -> float:
    """Largest relative distance of a greedy nearest matching of two root sets."""
    from scipy.optimize import linear_sum_assignment

    if roots.size != lam.size:
        return math.inf
    D = np.abs(roots[:, None] - lam[None, :])
    r, c = linear_sum_assignment(D)
    return float(np.max(D[r, c] / np.maximum(np.abs(lam[c]), 1.0)))


def routh_hurwitz(
    p: Parameters | ParameterSet, symbols, order: int = 2, *, slow=None, u=None
) -> RouthHurwitz:
    """Closed-form Routh-Hurwitz conditions of the order-``order`` singular-perturbation
    reduction of ``p`` (module docstring).

    Parameters
    ----------
    p : Parameters or ParameterSet
    symbols : str or sequence of str
        Parameter keys kept as symbols (``"area_factor_control,K_AG"``); 1 to 3 of them.
    order : int
        Order of the reduction: 2, 4, 6 or 8 for the motor model (the table of
        :mod:`lspump.reduce.nonlinear`).
    slow : sequence of str, optional
        Explicit slow states instead of ``order``.
    u : array_like, optional
        Inputs (A_o [m²], omega_p [rad/s], p_load [Pa]).

    Returns
    -------
    RouthHurwitz
    """
    import sympy as sp

    params, name = as_params(p, "routh_hurwitz: p")
    if isinstance(symbols, str):
        symbols = [s.strip() for s in symbols.split(",") if s.strip()]
    if not isinstance(symbols, (list, tuple)) or not symbols:
        raise LspumpTypeError(
            'routh_hurwitz: symbols: give 1 to 3 parameter keys, e.g. ["area_factor_control", "K_AG"]'
        )
    if len(symbols) > 3 or len(set(symbols)) != len(symbols):
        raise LspumpError(
            f"routh_hurwitz: symbols: give 1 to 3 distinct parameter keys, got {', '.join(symbols)}"
        )
    u = check_inputs(params, u)
    # the drift states (a cylinder's position) are parameters: symbolic_jacobian leaves them out
    fixed = set(trim(params, u).fixed)
    names = [n for n in model.state_names(params) if n not in fixed]
    if slow is None:
        slow = tuple(k for k in default_slow_states(params, order) if k not in fixed)
    else:
        slow = tuple(k for k in names if k in set(slow))
    fast = [k for k in names if k not in slow]
    J, syms, eq_syms, _, nominal = symbolic_jacobian(params, symbols, u=u)
    si = [names.index(k) for k in slow]
    fi = [names.index(k) for k in fast]
    s = sp.Symbol("s")
    Jss, Jsf = J.extract(si, si), J.extract(si, fi)
    Jfs, Jff = J.extract(fi, si), J.extract(fi, fi)
    M = (
        sp.Matrix(sp.BlockMatrix([[s * sp.eye(len(si)) - Jss, -Jsf], [-Jfs, -Jff]]).as_explicit())
        if fi
        else sp.Matrix(s * sp.eye(len(si)) - Jss)
    )
    # The determinant is multi-affine in the matrix entries: every entry that depends on a
    # symbol becomes one placeholder J_<row>_<col> (an entry of the scaled Jacobian), every
    # other entry is an exact rational, so the coefficients come out as exact polynomials in
    # the placeholders (no floating-point cancellation) and stay short.
    order_idx = si + fi
    entries: dict = {}
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            jij = J[order_idx[i], order_idx[j]]
            if isinstance(jij, sp.Basic) and jij.free_symbols:
                h = sp.Symbol(f"J_{names[order_idx[i]]}_{names[order_idx[j]]}", real=True)
                entries[h] = jij
                M[i, j] = (s if (i == j and i < len(si)) else 0) - h
    P = sp.expand(M.det(method="berkowitz"))
    coeffs = list(sp.Poly(P, s).all_coeffs())
    coeffs = [sp.Integer(0)] * (len(si) + 1 - len(coeffs)) + coeffs
    full_nominal = {**nominal, **{h: e.subs(nominal) for h, e in entries.items()}}
    b0 = complex(sp.N(coeffs[0].subs(full_nominal))).real
    if b0 == 0:
        raise LspumpError(
            "routh: the fast block of the Jacobian is singular at the design "
            "(the quasi-steady states are not determined)"
        )
    if b0 < 0:
        coeffs = [-c for c in coeffs]
    coeffs = [sp.expand(c) for c in coeffs]
    bs = sp.symbols(f"b0:{len(si) + 1}")
    col = routh_first_column(list(bs))
    return RouthHurwitz(
        name,
        tuple(symbols),
        tuple(eq_syms),
        len(si),
        tuple(slow),
        coeffs,
        col,
        {k: float(_value(params, k)) for k in symbols},
        {str(h): e for h, e in entries.items()},
        params,
        u,
    )
