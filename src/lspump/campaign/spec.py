"""Campaign specs: a TOML file that says which designs to analyse and how.

::

    [campaign]
    name = "scenario-2 tolerances"   # optional label
    params = "thesis-scenario2"      # a built-in set or a .toml file (relative to this file)
    # system = "my_system.toml"      # or a system file (relative to this file) instead of
                                     # params: its components' keys are COMPONENT.KEY in
                                     # [overrides], [vary] and [tolerance]
    sampler = "montecarlo"           # grid | lhs | sobol | halton | saltelli | montecarlo
    n = 2000                         # designs (saltelli: base samples, n (d + 2) designs)
    seed = 1
    levels = ["eig", "df", "sim"]    # eig is always included
    chunk_size = 100                 # optional: designs per task (default from the levels)

    [overrides]                      # on top of the set (SI numbers or texts with units)
    K_AG = 8

    [vary]                           # the samplers other than montecarlo
    K_AG = { low = 1, high = 30, scale = "log" }
    margin = { low = "18bar", high = "26bar" }
    V_c = { values = [1e-4, 2e-4] }  # grid only: explicit values; { low, high, n } also

    [tolerance]                      # montecarlo: around the base (nominal) values
    k_spool = { dist = "normal", rel_sd = 0.02 }
    d = { dist = "uniform", half_width = "5um" }

    [df]
    cases = ["actuator", "spool"]    # default both
    fraction = 1.0                   # a random (seeded) subset of the designs
    [sim]
    t_end = 6.0                      # s, from the operating point perturbed by 1/1000
    fraction = 0.2
    [sim.solver]                     # any field of lspump.Solver (rtol, atol, integrator ...)
    rtol = 1e-6                      # (rtol and atol may also stand in [sim] itself)
    atol = 1e-6
    [orbit]
    fraction = 1.0                   # exact periodic orbits, where the design is unstable
    segments = 2                     # any field of lspump.orbits.ShootingOptions
    tol = 1e-5
    [orbit.settle]                   # its settling simulation (SettleOptions)
    t_max = 30.0
    [orbit.solver]                   # the flow maps' integrator (default rtol = atol = 1e-9)
    rtol = 1e-9

Every problem is an :class:`~lspump.errors.LspumpError` raised before anything is computed,
naming the file, the line, the table and the key: ``spec.toml:7: [vary] K_AG: scale must be
'linear' or 'log', got 'logx'``.

The normalised spec (:class:`CampaignSpec`) holds the base parameters resolved to SI values.
Its hash (:attr:`CampaignSpec.spec_hash`) covers everything that determines the results (the
base values, the sampler and its settings, the levels and their options, the chunking), not
the label: a store refuses a spec with another hash.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .. import _check
from .._toml import Locator, did_you_mean, parse, path_argument, read_text
from .._version import __version__
from ..errors import LspumpError, LspumpTypeError
from ..model.parameters import Parameters, check_key, override_value
from ..orbits.options import SettleOptions, ShootingOptions
from ..orbits.shooting import ORBIT_SOLVER
from ..solve.solver import Solver
from ..units import parse_quantity

__all__ = [
    "CampaignSpec",
    "VaryKey",
    "Tolerance",
    "SimOptions",
    "load_spec",
    "parse_spec",
    "SAMPLERS",
    "LEVELS",
    "CASES",
    "params_hash",
    "design_hash",
    "FORMAT",
]

SAMPLERS = ("grid", "lhs", "sobol", "halton", "saltelli", "montecarlo")
LEVELS = ("eig", "df", "orbit", "sim")
CASES = ("actuator", "spool")
FORMAT = "lspump-campaign/1"
MAX_DESIGNS = 10_000_000

#: the keys each table may hold (None: parameter keys, checked against Parameters)
_TABLES: dict[str, tuple[str, ...] | None] = {
    "campaign": ("name", "params", "system", "sampler", "n", "seed", "levels", "chunk_size"),
    "overrides": None,  # parameter keys
    "vary": None,
    "tolerance": None,
    "df": ("fraction", "cases"),
    "sim": ("fraction", "t_end", "rtol", "atol", "solver"),
    "orbit": ("fraction", *ShootingOptions.field_names(), "settle", "solver"),
}
_VARY_FIELDS = ("low", "high", "scale", "n", "values")
_TOL_FIELDS = ("dist", "sd", "rel_sd", "half_width", "rel_half_width")
#: rough cost per design of each level [s] on one core (chunk sizing only)
_COST = {"eig": 8e-4, "df": 1.0e-3, "sim": 1.5e-2, "orbit": 3.0}
_CHUNK_SECONDS = 0.5
_MIN_CHUNK_SECONDS = 0.1


@dataclass(frozen=True)
class VaryKey:
    """One varied parameter: a range ``[low, high]`` (``scale`` linear or log) sampled by the
    campaign's sampler, or (grid) ``n`` points on it or explicit ``values`` [SI].

    Attributes
    ----------
    key : str
        The parameter (a :class:`~lspump.model.parameters.Parameters` field).
    low, high : float
        The range [SI units of ``key``], ``low < high`` (> 0 on a log scale).
    scale : {"linear", "log"}
        How unit-interval samples map onto the range.
    n : int or None
        Grid points on the range (grid sampler), >= 1.
    values : tuple of float or None
        Explicit grid values [SI units of ``key``] (grid sampler).
    """

    key: str
    low: float
    high: float
    scale: str = "linear"
    n: int | None = None
    values: tuple[float, ...] | None = None

    def axis(self):
        """The grid points of this key (grid sampler)."""
        import numpy as np

        if self.values is not None:
            return np.array(self.values, dtype=float)
        if self.scale == "log":
            return np.geomspace(self.low, self.high, self.n)
        return np.linspace(self.low, self.high, self.n)

    def from_unit(self, u):
        """Values [SI] of unit-interval samples ``u`` (linear or log scale).

        Parameters
        ----------
        u : array_like
            Samples [-], each in [0, 1].
        """
        import numpy as np

        u = np.asarray(u, dtype=float)
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return np.exp(lo + u * (hi - lo))
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True)
class Tolerance:
    """A manufacturing tolerance: ``dist`` normal (``width`` = standard deviation) or uniform
    (``width`` = half-width) around the nominal value, ``relative`` to it or absolute [SI].

    Attributes
    ----------
    key : str
        The parameter (a :class:`~lspump.model.parameters.Parameters` field).
    dist : {"normal", "uniform"}
        The distribution around the nominal value.
    width : float
        Standard deviation (normal) or half-width (uniform): a fraction [-] when
        ``relative``, else [SI units of ``key``].
    relative : bool
        ``width`` is relative to the nominal value.
    nominal : float
        The base set's value [SI units of ``key``].
    """

    key: str
    dist: str
    width: float
    relative: bool
    nominal: float

    @property
    def absolute_width(self) -> float:
        return self.width * abs(self.nominal) if self.relative else self.width


@dataclass(frozen=True)
class SimOptions:
    """The ``sim`` level: ``t_end`` [s] from the perturbed operating point, saved every
    ``dt_save`` [s], integrated by ``solver`` (``[sim.solver]``; its tolerances act on the
    scaled states).

    Parameters
    ----------
    t_end : float
        Simulated time [s], in (0, 60].
    dt_save : float
        Output interval [s].
    solver : Solver
        The integrator and its tolerances (default ``Solver()``, rtol = atol = 1e-6).
    """

    t_end: float = 6.0
    dt_save: float = 5e-4
    solver: Solver = Solver()

    @property
    def rtol(self) -> float:
        return self.solver.rtol

    @property
    def atol(self) -> float:
        return self.solver.atol

    def to_dict(self) -> dict[str, Any]:
        """``t_end``, ``rtol``, ``atol``, ``dt_save`` and, when any other solver setting is not
        its default, the whole ``solver`` (so the hash of an existing spec is unchanged)."""
        d: dict[str, Any] = {
            "t_end": self.t_end,
            "rtol": self.rtol,
            "atol": self.atol,
            "dt_save": self.dt_save,
        }
        if self.solver != Solver(rtol=self.rtol, atol=self.atol):
            d["solver"] = self.solver.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "SimOptions":
        solver = (
            Solver(**d["solver"])
            if "solver" in d
            else Solver(rtol=float(d.get("rtol", 1e-6)), atol=float(d.get("atol", 1e-6)))
        )
        return cls(float(d["t_end"]), float(d.get("dt_save", 5e-4)), solver)


@dataclass(frozen=True)
class CampaignSpec:
    """A validated, normalised campaign spec (see the module docstring).

    Attributes
    ----------
    name : str
        The campaign's label (``[campaign] name``; not part of the hash).
    params : str
        The parameter set named by the spec (a built-in name or a TOML path).
    base : Parameters
        The base design, overrides applied [SI].
    overrides : mapping of str to float
        ``[overrides]`` resolved to SI values [SI units of each key].
    sampler : {"grid", "lhs", "sobol", "halton", "saltelli", "montecarlo"}
        How the designs are drawn.
    n : int
        Designs (Saltelli: base samples), >= 1.
    seed : int
        Seed of the sampler and of the level subsets, >= 0.
    levels : tuple of {"eig", "df", "orbit", "sim"}
        The analysis levels (``eig`` always included).
    vary : tuple of VaryKey
        The varied keys (every sampler but montecarlo).
    tolerance : tuple of Tolerance
        The manufacturing tolerances (montecarlo).
    fractions : mapping of str to float
        Share of the designs each level runs on [-], in (0, 1].
    cases : tuple of {"actuator", "spool"}
        The saturation cases of the ``df`` level.
    sim : SimOptions
        The ``sim`` level's settings (``[sim]``, ``[sim.solver]``).
    orbit : ShootingOptions
        The ``orbit`` level's shooting settings (``[orbit]``, ``[orbit.settle]``).
    orbit_solver : Solver
        The flow-map integrator of the ``orbit`` level (``[orbit.solver]``).
    chunk_size : int
        Designs per task, >= 1.
    source : str
        The spec file ("" for a text).
    text : str
        The spec's TOML text, as read.
    system : str
        The system file named by ``[campaign] system`` ("" when the spec names a parameter
        set); its circuit is in ``base`` (and so in the hash).
    """

    name: str
    params: str
    base: Parameters
    overrides: Mapping[str, float]
    sampler: str
    n: int
    seed: int
    levels: tuple[str, ...]
    vary: tuple[VaryKey, ...] = ()
    tolerance: tuple[Tolerance, ...] = ()
    fractions: Mapping[str, float] = field(default_factory=dict)
    cases: tuple[str, ...] = CASES
    sim: SimOptions = SimOptions()
    orbit: ShootingOptions = ShootingOptions()
    orbit_solver: Solver = ORBIT_SOLVER
    chunk_size: int = 100
    source: str = ""
    text: str = ""
    system: str = ""

    # ------------------------------------------------------------------ derived
    @property
    def keys(self) -> tuple[str, ...]:
        """The parameter keys that differ between designs (the input columns)."""
        return tuple(v.key for v in self.vary) or tuple(t.key for t in self.tolerance)

    @property
    def n_designs(self) -> int:
        if self.sampler == "grid":
            return math.prod(len(v.axis()) for v in self.vary)
        if self.sampler == "saltelli":
            return self.n * (len(self.vary) + 2)
        return self.n

    @property
    def n_chunks(self) -> int:
        return -(-self.n_designs // self.chunk_size)

    def chunk_range(self, k: int) -> tuple[int, int]:
        """Design indices ``[start, stop)`` of chunk ``k``.

        Parameters
        ----------
        k : int
            Chunk index, 0 .. :attr:`n_chunks` − 1.
        """
        start = k * self.chunk_size
        return start, min(start + self.chunk_size, self.n_designs)

    def fraction(self, level: str) -> float:
        """The share of the designs ``level`` runs on (1 for eig).

        Parameters
        ----------
        level : {"eig", "df", "orbit", "sim"}
            An analysis level; 0 when the campaign does not run it.
        """
        return float(self.fractions.get(level, 1.0)) if level in self.levels else 0.0

    def identity(self) -> dict[str, Any]:
        """Everything that determines the results, JSON-safe (the hash's input). The orbit
        level's options and solver enter only when they are not the defaults (the hash of a
        spec written before they could be set is unchanged)."""
        ident = {
            "format": FORMAT,
            "base": {k: v for k, v in self.base.to_dict().items()},
            "sampler": self.sampler,
            "n": self.n,
            "seed": self.seed,
            "levels": list(self.levels),
            "vary": [
                dataclasses.asdict(v) | {"values": list(v.values) if v.values else None}
                for v in self.vary
            ],
            "tolerance": [dataclasses.asdict(t) for t in self.tolerance],
            "fractions": {k: float(v) for k, v in sorted(self.fractions.items())},
            "cases": list(self.cases),
            "sim": self.sim.to_dict(),
            "chunk_size": self.chunk_size,
        }
        if self.orbit != ShootingOptions() or self.orbit_solver != ORBIT_SOLVER:
            ident["orbit"] = {
                "options": self.orbit.to_dict(),
                "solver": self.orbit_solver.to_dict(),
            }
        return ident

    @property
    def spec_hash(self) -> str:
        """SHA-256 of :meth:`identity` (canonical JSON; floats written exactly)."""
        return _sha(self.identity())

    def to_dict(self) -> dict[str, Any]:
        """The spec as stored in a campaign store's manifest."""
        d = {
            "name": self.name,
            "params": self.params,
            "overrides": dict(self.overrides),
            "source": self.source,
            "n_designs": self.n_designs,
            "n_chunks": self.n_chunks,
            **self.identity(),
        }
        if self.system:  # a label (the circuit itself is in base): only when given
            d["system"] = self.system
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "CampaignSpec":
        """The spec back from :meth:`to_dict` (as a store keeps it); its hash is unchanged.

        Parameters
        ----------
        d : mapping
            A :meth:`to_dict` document (a store's ``spec.json``).
        """
        try:
            base = Parameters(**d["base"])
            vary = tuple(
                VaryKey(
                    v["key"],
                    float(v["low"]),
                    float(v["high"]),
                    v["scale"],
                    v["n"],
                    tuple(v["values"]) if v["values"] else None,
                )
                for v in d["vary"]
            )
            tol = tuple(Tolerance(**t) for t in d["tolerance"])
            spec = cls(
                name=d.get("name", ""),
                params=d.get("params", ""),
                base=base,
                overrides=dict(d.get("overrides", {})),
                sampler=d["sampler"],
                n=int(d["n"]),
                seed=int(d["seed"]),
                levels=tuple(d["levels"]),
                vary=vary,
                tolerance=tol,
                fractions=dict(d["fractions"]),
                cases=tuple(d["cases"]),
                sim=SimOptions.from_dict(d["sim"]),
                orbit=ShootingOptions.from_dict(d["orbit"]["options"])
                if "orbit" in d
                else ShootingOptions(),
                orbit_solver=Solver(**d["orbit"]["solver"]) if "orbit" in d else ORBIT_SOLVER,
                chunk_size=int(d["chunk_size"]),
                source=d.get("source", ""),
                system=d.get("system", ""),
            )
        except (KeyError, TypeError, ValueError) as e:
            raise LspumpError(f"campaign spec record is incomplete or damaged ({e})") from None
        return spec

    def differences(self, other: Mapping[str, Any]) -> list[str]:
        """The top-level entries of :meth:`identity` in which ``other`` (a stored identity)
        differs from this spec.

        Parameters
        ----------
        other : mapping
            A stored :meth:`identity` (a store's manifest).
        """
        mine = self.identity()
        out = []
        # the stored record holds labels too: not compared ("orbit" is in an identity only
        # when its settings are not the defaults)
        for k in sorted(set(mine) | ({"orbit"} & set(other))):
            if json.dumps(mine.get(k), sort_keys=True) != json.dumps(other.get(k), sort_keys=True):
                if k == "base":
                    a, b = mine.get("base", {}), other.get("base", {}) or {}
                    keys = [x for x in sorted(set(a) | set(b)) if a.get(x) != b.get(x)]
                    out.append(
                        "base parameter(s) "
                        + ", ".join(keys[:6])
                        + (" ..." if len(keys) > 6 else "")
                    )
                elif isinstance(mine.get(k), (int, float, str)) and k in other:
                    out.append(f"{k} ({other.get(k)!r} in the store, {mine.get(k)!r} here)")
                else:
                    out.append(k)
        return out


def _sha(obj) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def params_hash(p: Parameters) -> str:
    """16 hex digits identifying a parameter set by its SI values (every field).

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    return _sha({k: v for k, v in p.to_dict().items()})[:16]


def design_hash(p: Parameters) -> str:
    """16 hex digits identifying one design by all its parameter values (SI), together with the
    lspump version that analysed it.

    Parameters
    ----------
    p : Parameters
        The design.
    """
    return _sha({"lspump": __version__, **p.to_dict()})[:16]


# ---------------------------------------------------------------------- locating lines
class _Where:
    """Error helper: ``file:line: [table] key: message``."""

    def __init__(self, source: str, text: str):
        self.source = source or "campaign spec"
        self.loc = Locator(text)

    def error(
        self, msg: str, table: str | None = None, key: str | None = None, field_: str | None = None
    ) -> LspumpError:
        line = self.loc.find(table, key, field_) if table else None
        place = f"{self.source}:{line}" if line else self.source
        what = f"[{table}]" if table else ""
        if key:
            what += f" {key}"
        if field_:
            what += f".{field_}"
        return LspumpError(f"{place}: {what + ': ' if what else ''}{msg}")


# ---------------------------------------------------------------------- parsing
def load_spec(path: str | os.PathLike) -> CampaignSpec:
    """Read and validate a campaign spec file (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The campaign spec TOML file.
    """
    p = path_argument(path, "campaign spec")
    return parse_spec(read_text(p, "campaign spec"), source=str(p), base_dir=p.resolve().parent)


def parse_spec(
    text: str, *, source: str = "", base_dir: str | os.PathLike | None = None
) -> CampaignSpec:
    """Validate the TOML ``text`` of a campaign spec; ``base_dir`` resolves a relative
    ``params`` file (default: the working folder).

    Parameters
    ----------
    text : str
        TOML text of a campaign spec.
    source : str
        Name of the text in error messages (a file name).
    base_dir : str or path-like, optional
        Folder a relative ``params`` file is resolved against; default the working folder.
    """
    import warnings

    if not isinstance(text, str):  # an AttributeError deep in the TOML reader
        raise LspumpTypeError(
            f"parse_spec: text must be the TOML text (str), got {type(text).__name__}; "
            "read a file with load_spec(path)"
        )
    where = _Where(source, text)
    doc = parse(text, where.source)
    for t, body in doc.items():
        if t not in _TABLES:
            line = where.loc.find(t) or where.loc.find("", t)
            place = f"{where.source}:{line}" if line else where.source
            raise LspumpError(
                f"{place}: unknown table or key [{t}]{did_you_mean(t, _TABLES)}; "
                f"tables: {', '.join('[' + k + ']' for k in _TABLES)}"
            )
        if not isinstance(body, dict):
            raise where.error(f"must be a table ([{t}]), got {type(body).__name__}", t)
    camp = doc.get("campaign")
    if camp is None:
        raise LspumpError(
            f"{where.source}: no [campaign] table (it names params, sampler, n, seed and levels)"
        )
    for t in ("campaign", "df", "sim", "orbit"):
        allowed = _TABLES[t] or ()
        for k in camp if t == "campaign" else doc.get(t, {}):
            if k not in allowed:
                raise where.error(
                    f"unknown key{did_you_mean(k, allowed)}; keys: {', '.join(allowed)}", t, k
                )

    def text_of(k, default=None):
        v = camp.get(k, default)
        if v is not None and not isinstance(v, str):
            raise where.error(f"must be a text, got {type(v).__name__} {v!r}", "campaign", k)
        return v

    def int_of(table, body, k, default, lo, hi):
        try:
            return _check.integer(body.get(k, default), "", lo=lo, hi=hi)
        except LspumpError as e:
            raise where.error(str(e), table, k) from None

    name = text_of("name", "") or ""
    system = text_of("system")
    if system is not None and "params" in camp:
        raise where.error(
            "give either params (a parameter set) or system (a system file, which names its "
            "pump set itself), not both",
            "campaign",
            "system",
        )
    params = text_of("params", "thesis") if system is None else system
    sampler = text_of("sampler")
    if sampler is None:
        raise where.error(f"missing; one of {', '.join(SAMPLERS)}", "campaign")
    if sampler not in SAMPLERS:
        raise where.error(
            f"unknown sampler {sampler!r}{did_you_mean(sampler, SAMPLERS)}; use one "
            f"of {', '.join(SAMPLERS)}",
            "campaign",
            "sampler",
        )
    seed = int_of("campaign", camp, "seed", 0, 0, 2**63 - 1)
    levels_raw = camp.get("levels", ["eig"])
    if not isinstance(levels_raw, list) or not all(isinstance(v, str) for v in levels_raw):
        raise where.error(
            f'must be a list of texts such as ["eig", "df"], got {levels_raw!r}',
            "campaign",
            "levels",
        )
    for lv in levels_raw:
        if lv not in LEVELS:
            raise where.error(
                f"unknown level {lv!r}{did_you_mean(lv, LEVELS)}; levels: {', '.join(LEVELS)}",
                "campaign",
                "levels",
            )
    if len(set(levels_raw)) != len(levels_raw):
        raise where.error("a level is listed twice", "campaign", "levels")
    levels = tuple(lv for lv in LEVELS if lv == "eig" or lv in levels_raw)
    for t in ("df", "sim", "orbit"):
        if t in doc and t not in levels:
            raise where.error(f"[{t}] is given but {t!r} is not in [campaign] levels", t)

    # base parameters and overrides
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    from ..model.sets import load_set

    ref = params
    if params.lower().endswith(".toml") or os.sep in params:
        pp = Path(params)
        ref = str(pp if pp.is_absolute() else base_dir / pp)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # atypical values are the user's choice here
            if system is not None:
                from ..model.system_file import load_system

                pset = load_system(ref)
            else:
                pset = load_set(ref)
    except LspumpError as e:
        raise where.error(str(e), "campaign", "system" if system else "params") from None
    overrides: dict[str, float] = {}
    for k, v in _component_keys(doc.get("overrides", {}), ()).items():
        try:
            if "." in k:  # a component's parameter COMPONENT.KEY
                cs = _component_spec(pset.params, k)
                overrides[k] = _number(
                    v, k, cs.unit if cs.unit != "-" else None, f"[overrides] {k}"
                )
                continue
            f = check_key(k)
            if f.metadata["check"] != "number":
                raise LspumpError(f"{k} is not a numeric parameter")
            overrides[k] = float(override_value(k, v))
        except LspumpError as e:
            raise where.error(str(e), "overrides", k) from None
    try:
        base = pset.params.replace(**overrides)
    except LspumpError as e:
        bad = e.argument if e.argument in overrides else None
        if bad is None:  # an error without its argument: the first override that fails alone
            bad = next((k for k in overrides if _fails(pset.params, k, overrides[k])), None)
        raise where.error(str(e), "overrides", bad) from None

    vary = _parse_vary(_component_keys(doc.get("vary", {}), _VARY_FIELDS), base, sampler, where)
    both = [v.key for v in vary if v.key in overrides]
    if both:  # the override was silently ignored
        raise where.error(
            f"{both[0]} is also set in [overrides]; a varied key takes its values from [vary] "
            "(remove one of them)",
            "vary",
            both[0],
        )
    tolerance = _parse_tolerance(
        _component_keys(doc.get("tolerance", {}), _TOL_FIELDS), base, where
    )
    if sampler == "montecarlo":
        if vary:
            raise where.error(
                "the montecarlo sampler draws around the base design from "
                "[tolerance]; [vary] is for the other samplers",
                "vary",
            )
        if not tolerance:
            raise LspumpError(
                f"{where.source}: sampler 'montecarlo' needs a [tolerance] table "
                '(key = { dist = "normal", rel_sd = 0.02 })'
            )
    else:
        if tolerance:
            raise where.error(
                f"[tolerance] is for sampler 'montecarlo', not {sampler!r}", "tolerance"
            )
        if not vary:
            raise LspumpError(
                f"{where.source}: sampler {sampler!r} needs a [vary] table "
                "(key = { low = ..., high = ... })"
            )
    # n
    d = len(vary)
    if sampler == "grid":
        explicit = all(v.n is not None or v.values is not None for v in vary)
        if "n" in camp:
            n = int_of("campaign", camp, "n", 1, 1, MAX_DESIGNS)
            if not explicit:
                k = round(n ** (1.0 / d))
                if k**d != n:
                    raise where.error(
                        f"n = {n} is not a whole number of points per key to the "
                        f"power {d}; give n per key in [vary] "
                        "(key = { low, high, n })",
                        "campaign",
                        "n",
                    )
                vary = tuple(
                    dataclasses.replace(v, n=k) if v.n is None and v.values is None else v
                    for v in vary
                )
        elif not explicit:
            raise where.error(
                "the grid sampler needs n (points per key in [vary], or the total in [campaign] n)",
                "campaign",
            )
        total = math.prod(len(v.axis()) for v in vary)
        if "n" in camp and total != camp["n"]:
            raise where.error(
                f"n = {camp['n']} but the grid in [vary] has {total} points", "campaign", "n"
            )
        n = total
    else:
        if "n" not in camp:
            raise where.error(
                f"missing n (the number of designs of sampler {sampler!r})", "campaign"
            )
        n = int_of("campaign", camp, "n", 1, 1, MAX_DESIGNS)
        if sampler == "saltelli":
            if n & (n - 1):
                raise where.error(
                    f"a Saltelli design needs n (its base sample) a power of 2, got {n}",
                    "campaign",
                    "n",
                )
            if n * (d + 2) > MAX_DESIGNS:
                raise where.error(
                    f"n (d + 2) = {n * (d + 2)} designs exceed {MAX_DESIGNS}", "campaign", "n"
                )
    if (n * (d + 2) if sampler == "saltelli" else n) > MAX_DESIGNS:
        raise where.error(f"{n} designs exceed {MAX_DESIGNS}", "campaign")

    # level options
    fractions: dict[str, float] = {}
    for t in ("df", "sim", "orbit"):
        body = doc.get(t, {})
        if "fraction" in body:
            try:
                fractions[t] = _check.real(body["fraction"], "", lo=0, hi=1, lo_open=True)
            except LspumpError as e:
                raise where.error(str(e), t, "fraction") from None
    cases: tuple[str, ...] = CASES
    if "cases" in doc.get("df", {}):
        cv = doc["df"]["cases"]
        if not isinstance(cv, list) or not cv or not all(isinstance(c, str) for c in cv):
            raise where.error(
                f"must be a non-empty list of 'actuator', 'spool', got {cv!r}", "df", "cases"
            )
        for c in cv:
            if c not in CASES:
                raise where.error(
                    f"unknown case {c!r}{did_you_mean(c, CASES)}; cases: actuator, spool",
                    "df",
                    "cases",
                )
        if len(set(cv)) != len(cv):
            raise where.error("a case is listed twice", "df", "cases")
        cases = tuple(c for c in CASES if c in cv)
    sim = _parse_sim(doc.get("sim", {}), where)
    orbit, orbit_solver = _parse_orbit(doc.get("orbit", {}), where)
    # chunking
    if "chunk_size" in camp:
        chunk = int_of("campaign", camp, "chunk_size", 1, 1, 100_000)
    else:
        total = n * (d + 2) if sampler == "saltelli" else n
        cost = sum(_COST[lv] * (fractions.get(lv, 1.0)) for lv in levels)
        if "sim" in levels:
            cost += _COST["sim"] * (sim.t_end / 6.0 - 1.0) * fractions.get("sim", 1.0)
        if "df" in levels:
            cost += _COST["df"] * (len(cases) - 1) * fractions.get("df", 1.0)
        # ~0.5 s of work per task, at least 16 tasks where that leaves >= 0.1 s each
        chunk = min(int(round(_CHUNK_SECONDS / cost)), -(-total // 16), 5000)
        chunk = max(1, chunk, min(int(round(_MIN_CHUNK_SECONDS / cost)), total))
    return CampaignSpec(
        name=name,
        params=params,
        base=base,
        overrides=overrides,
        sampler=sampler,
        n=n,
        seed=seed,
        levels=levels,
        vary=vary,
        tolerance=tolerance,
        fractions=fractions,
        cases=cases,
        sim=sim,
        orbit=orbit,
        orbit_solver=orbit_solver,
        chunk_size=chunk,
        source=source,
        text=text,
        system=system or "",
    )


def _number(v, key: str, unit: str | None, what: str) -> float:
    """A TOML value as an SI number: a number, or a text with a unit."""
    if isinstance(v, str):
        return parse_quantity(v, unit, what=what)
    if not _check.is_real(v):
        raise LspumpError(f"expected a number or a text with a unit, got {type(v).__name__} {v!r}")
    return _check.real(v, "")


_SET_KEYS = frozenset(f.name for f in dataclasses.fields(Parameters))


def _component_keys(body: Mapping[str, Any], fields: tuple[str, ...]) -> dict[str, Any]:
    """``body`` with TOML's dotted keys flattened back: ``ls_line.volume = { low, high }``
    (unquoted) reads as ``{"ls_line": {"volume": {...}}}``; a table whose keys are not the
    entry's ``fields`` is a component's keys, ``"ls_line.volume"`` again."""
    out: dict[str, Any] = {}
    for k, v in body.items():
        if isinstance(v, dict) and v and not set(v) <= set(fields) and k not in _SET_KEYS:
            for sub, entry in v.items():
                out[f"{k}.{sub}"] = entry
        else:
            out[k] = v
    return out


def _check_physical(base: Parameters, key: str, value: float) -> None:
    base.replace(**{key: value})


def _component_spec(base: Parameters, key: str):
    """The ParamSpec of a system's component key ``COMPONENT.KEY`` (an error naming the
    component and the key, with the nearest names, when the system has none)."""
    comp, _, k = key.partition(".")
    if base.circuit is None:
        raise LspumpError(
            f"{key}: the parameter set has no components; name a system file "
            '([campaign] system = "FILE.toml") to vary a component\'s parameter'
        )
    names = base.circuit.names()
    if comp not in names:
        raise LspumpError(
            f"the system has no component {comp!r}{did_you_mean(comp, names)}; its "
            f"components: {', '.join(names)}"
        )
    inst = base.system.component(comp)
    specs = {p.key: p for p in inst.parameters} if not inst.legacy else {}
    if k not in specs:
        raise LspumpError(
            f"component {comp} ({inst.type}) has no parameter {k!r}{did_you_mean(k, specs)}"
            f"; its parameters: {', '.join(specs) or 'none (the thesis values are the set keys)'}"
        )
    return specs[k]


class _Range:
    """A component parameter's physical range with the interface of the set's ranges."""

    def __init__(self, spec):
        self.lo, self.hi = spec.physical
        self.lo_open = spec.lo_open
        self._spec = spec

    def contains(self, v: float) -> bool:
        return self._spec.contains(v)

    def text(self, unit: str = "") -> str:
        return self._spec.range_text()


def _key_meta(base: Parameters, key: str) -> dict[str, Any]:
    """``check``, ``unit``, ``integer``, ``physical`` (a range), ``physical_text`` and
    ``nominal`` [SI] of a set's key or of a component key ``COMPONENT.KEY``."""
    if "." in key:
        cs = _component_spec(base, key)
        return {
            "check": "number",
            "unit": cs.unit if cs.unit != "-" else "",
            "integer": cs.integer,
            "physical": _Range(cs),
            "physical_text": cs.range_text(),
            "nominal": base.circuit.values()[key],
        }
    f = check_key(key)
    md = f.metadata
    out = {"check": md["check"], "unit": md.get("unit", ""), "integer": md.get("integer", False)}
    if md["check"] == "number":
        out.update(
            physical=md["physical"],
            physical_text=md["physical"].text(md["unit"]),
            nominal=getattr(base, key),
        )
    return out


def _parse_vary(body: dict, base: Parameters, sampler: str, where: _Where) -> tuple[VaryKey, ...]:
    out = []
    for key, entry in body.items():
        try:
            meta = _key_meta(base, key)
        except LspumpError as e:
            raise where.error(str(e), "vary", key) from None
        if meta["check"] != "number":
            raise where.error("is not a numeric parameter", "vary", key)
        if not isinstance(entry, dict):
            raise where.error(
                "expected a table { low = ..., high = ... }"
                + (" or { values = [...] }" if sampler == "grid" else "")
                + f", got {entry!r}",
                "vary",
                key,
            )
        for fld in entry:
            if fld not in _VARY_FIELDS:
                raise where.error(
                    f"unknown field {fld!r}{did_you_mean(fld, _VARY_FIELDS)}; "
                    f"fields: {', '.join(_VARY_FIELDS)}",
                    "vary",
                    key,
                    fld,
                )
        unit = meta["unit"] or None
        integer = meta["integer"]
        if "values" in entry:
            if sampler != "grid":
                raise where.error(
                    f"explicit values are for the grid sampler; sampler "
                    f"{sampler!r} needs {{ low, high }}",
                    "vary",
                    key,
                    "values",
                )
            extra = [x for x in ("low", "high", "n", "scale") if x in entry]
            if extra:
                raise where.error(
                    f"give either values or low/high/n, not both ({extra[0]})",
                    "vary",
                    key,
                    extra[0],
                )
            vals = entry["values"]
            if not isinstance(vals, list) or not vals:
                raise where.error(f"must be a non-empty list, got {vals!r}", "vary", key, "values")
            try:
                xs = tuple(_number(v, key, unit, f"[vary] {key}") for v in vals)
            except LspumpError as e:
                raise where.error(str(e), "vary", key, "values") from None
            if len(set(xs)) != len(xs):
                raise where.error("a value is listed twice", "vary", key, "values")
            for x in xs:
                if integer and x != int(x):
                    raise where.error(f"{key} is a whole number, got {x}", "vary", key, "values")
                try:
                    _check_physical(base, key, x)
                except LspumpError as e:
                    raise where.error(str(e), "vary", key, "values") from None
            out.append(VaryKey(key, min(xs), max(xs), "linear", None, xs))
            continue
        for fld in ("low", "high"):
            if fld not in entry:
                raise where.error(
                    f"missing {fld!r} (a range is {{ low = ..., high = ... }})", "vary", key
                )
        try:
            lo = _number(entry["low"], key, unit, f"[vary] {key} low")
        except LspumpError as e:
            raise where.error(str(e), "vary", key, "low") from None
        try:
            hi = _number(entry["high"], key, unit, f"[vary] {key} high")
        except LspumpError as e:
            raise where.error(str(e), "vary", key, "high") from None
        if lo == hi:
            raise where.error(f"empty range: low = high = {lo:g}", "vary", key)
        if lo > hi:
            raise where.error(f"low = {lo:g} is above high = {hi:g}", "vary", key)
        scale = entry.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise where.error(
                f"scale must be 'linear' or 'log', got {scale!r}", "vary", key, "scale"
            )
        if scale == "log" and lo <= 0:
            raise where.error(f"a log scale needs low > 0, got {lo:g}", "vary", key, "low")
        for fld, x in (("low", lo), ("high", hi)):
            try:
                _check_physical(base, key, x)
            except LspumpError as e:
                raise where.error(str(e), "vary", key, fld) from None
        npts = None
        if "n" in entry:
            if sampler != "grid":
                raise where.error(
                    f"points per key are for the grid sampler; sampler "
                    f"{sampler!r} takes the total in [campaign] n",
                    "vary",
                    key,
                    "n",
                )
            try:
                npts = _check.integer(entry["n"], "", lo=2, hi=100_000)
            except LspumpError as e:
                raise where.error(str(e), "vary", key, "n") from None
        if integer:
            raise where.error(
                f"{key} is a whole number; vary it on a grid with values = [...]", "vary", key
            )
        out.append(VaryKey(key, lo, hi, scale, npts, None))
    return tuple(out)


def _parse_tolerance(body: dict, base: Parameters, where: _Where) -> tuple[Tolerance, ...]:
    out = []
    for key, entry in body.items():
        try:
            meta = _key_meta(base, key)
        except LspumpError as e:
            raise where.error(str(e), "tolerance", key) from None
        if meta["check"] != "number":
            raise where.error("is not a numeric parameter", "tolerance", key)
        if meta["integer"]:
            raise where.error(f"{key} is a whole number; it has no tolerance", "tolerance", key)
        if not isinstance(entry, dict):
            raise where.error(
                f'expected a table {{ dist = "normal", rel_sd = 0.02 }}, got {entry!r}',
                "tolerance",
                key,
            )
        for fld in entry:
            if fld not in _TOL_FIELDS:
                raise where.error(
                    f"unknown field {fld!r}{did_you_mean(fld, _TOL_FIELDS)}; "
                    f"fields: {', '.join(_TOL_FIELDS)}",
                    "tolerance",
                    key,
                    fld,
                )
        dist = entry.get("dist")
        if dist is None:
            raise where.error("missing dist ('normal' or 'uniform')", "tolerance", key)
        if dist not in ("normal", "uniform"):
            raise where.error(
                f"unknown distribution {dist!r}; use 'normal' or 'uniform'",
                "tolerance",
                key,
                "dist",
            )
        allowed = ("sd", "rel_sd") if dist == "normal" else ("half_width", "rel_half_width")
        given = [x for x in ("sd", "rel_sd", "half_width", "rel_half_width") if x in entry]
        wrong = [x for x in given if x not in allowed]
        if wrong:
            raise where.error(
                f"{wrong[0]} does not belong to a {dist} distribution (use {' or '.join(allowed)})",
                "tolerance",
                key,
                wrong[0],
            )
        if len(given) != 1:
            raise where.error(f"give exactly one of {', '.join(allowed)}", "tolerance", key)
        fld = given[0]
        relative = fld.startswith("rel_")
        unit = None if relative else (meta["unit"] or None)
        try:
            width = _number(entry[fld], key, unit, f"[tolerance] {key} {fld}")
        except LspumpError as e:
            raise where.error(str(e), "tolerance", key, fld) from None
        if not width > 0:
            raise where.error(f"must be > 0, got {width:g}", "tolerance", key, fld)
        nominal = float(meta["nominal"])
        if relative and nominal == 0:
            raise where.error(
                f"the nominal {key} is 0: a relative tolerance is 0; give an "
                f"absolute {'sd' if dist == 'normal' else 'half_width'}",
                "tolerance",
                key,
                fld,
            )
        if relative and width >= 1 and dist == "uniform":
            raise where.error(
                f"a relative half-width of {width:g} reaches zero or below", "tolerance", key, fld
            )
        outside = _outside_physical(meta["physical"], nominal, dist, width, relative)
        if outside > _WARN_OUTSIDE:  # rel_sd = 1e6 ran silently
            rng = meta["physical_text"]
            text = (
                f"{fld} = {width:g}: {100 * outside:.3g} % of the samples would fall outside "
                f"the physical range {rng} of {key} (nominal {nominal:g}) and be invalid "
                "designs; a manufacturing tolerance is a small fraction of the nominal value"
            )
            if outside >= _MAX_OUTSIDE:
                raise where.error(text, "tolerance", key, fld)
            import warnings

            from ..errors import ParameterRangeWarning

            warnings.warn(
                f"{where.source}: [tolerance] {key}: {text}", ParameterRangeWarning, stacklevel=3
            )
        out.append(Tolerance(key, dist, width, relative, nominal))
    return tuple(out)


#: the share of a tolerance's samples outside the parameter's physical range (invalid designs)
#: above which the spec is warned about, and from which it is refused (the campaign would
#: mostly measure the physical limits, not the tolerance)
_WARN_OUTSIDE = 0.01
_MAX_OUTSIDE = 1.0 / 3.0


def _outside_physical(rng, nominal: float, dist: str, width: float, relative: bool) -> float:
    """The probability that a sample of the tolerance falls outside the physical range."""
    import math

    w = width * abs(nominal) if relative else width
    if not (math.isfinite(w) and w > 0):
        return 1.0
    if dist == "normal":

        def cdf(x: float) -> float:
            return 0.5 * math.erfc(-(x - nominal) / (w * math.sqrt(2.0)))

        return min(1.0, cdf(rng.lo) + (1.0 - cdf(rng.hi)))
    lo, hi = nominal - w, nominal + w
    below = max(0.0, min(rng.lo, hi) - lo)
    above = max(0.0, hi - max(rng.hi, lo))
    return min(1.0, (below + above) / (2 * w))


def _fails(base: Parameters, key: str, value: float) -> bool:
    try:
        base.replace(**{key: value})
    except LspumpError:
        return True
    return False


def _settings(cls, body: Any, where: _Where, table: str, sub: str | None = None, **extra):
    """``cls(**body, **extra)`` (an option object or a :class:`Solver`) from a TOML table, every
    problem located at its key: an unknown key (with the nearest), a bad value (each key
    checked on its own first), then what only the whole says (``e.argument``)."""
    if not isinstance(body, dict):
        raise where.error(
            f"must be a table ([{table}.{sub}]), got {type(body).__name__} {body!r}", table, sub
        )
    names = [f.name for f in dataclasses.fields(cls) if f.name not in extra]

    def err(msg, k=None):
        return where.error(msg, table, sub, k) if sub else where.error(msg, table, k)

    for k in body:
        if k not in names:
            raise err(f"unknown key{did_you_mean(k, names)}; keys: {', '.join(names)}", k)
    for k, v in body.items():
        try:
            cls(**{k: v})
        except LspumpError as e:
            raise err(str(e), k) from None
    try:
        return cls(**body, **extra)
    except LspumpError as e:
        raise err(str(e), e.argument if e.argument in body else None) from None


def _solver_table(body: dict, table: str, where: _Where, default: Solver) -> Solver:
    """``[table.solver]`` on top of ``default``; ``rtol``/``atol`` may also stand in
    ``[table]`` itself (spec files written before the solver table), not in both."""
    sub = dict(body.get("solver", {})) if isinstance(body.get("solver", {}), dict) else None
    if sub is None:
        _settings(Solver, body["solver"], where, table, "solver")  # raises the located error
        raise AssertionError  # pragma: no cover
    for k in ("rtol", "atol"):
        if k in body and k in sub:
            raise where.error(f"{k} is given here and in [{table}.solver]: give it once", table, k)
    legacy = {k: body[k] for k in ("rtol", "atol") if k in body}
    for k, v in legacy.items():
        try:
            Solver(**{k: v})
        except LspumpError as e:
            raise where.error(str(e), table, k) from None
    given = _settings(Solver, sub, where, table, "solver")
    changed = {f.name: getattr(given, f.name) for f in dataclasses.fields(Solver) if f.name in sub}
    return dataclasses.replace(default, **legacy, **changed)


def _parse_sim(body: dict, where: _Where) -> SimOptions:
    from ..solve.simulation import check_time_grid

    opts = SimOptions()
    t_end = opts.t_end
    if "t_end" in body:
        try:
            t_end = _check.real(body["t_end"], "", lo=0, hi=60, lo_open=True, unit="s")
        except LspumpError as e:
            raise where.error(str(e), "sim", "t_end") from None
    try:
        check_time_grid(t_end, opts.dt_save, what_t="t_end")
    except LspumpError as e:
        raise where.error(str(e), "sim", "t_end") from None
    solver = _solver_table(body, "sim", where, opts.solver)
    return SimOptions(t_end, opts.dt_save, solver)


def _parse_orbit(body: dict, where: _Where) -> tuple[ShootingOptions, Solver]:
    """``[orbit]``: every :class:`~lspump.orbits.options.ShootingOptions` field,
    ``[orbit.settle]`` (:class:`~lspump.orbits.options.SettleOptions`) and ``[orbit.solver]``
    (:class:`~lspump.solve.solver.Solver`, default rtol = atol = 1e-9)."""
    settle = _settings(SettleOptions, body.get("settle", {}), where, "orbit", "settle")
    fields = {k: v for k, v in body.items() if k in ShootingOptions.field_names()}
    options = _settings(ShootingOptions, fields, where, "orbit", settle=settle)
    solver = _solver_table({"solver": body.get("solver", {})}, "orbit", where, ORBIT_SOLVER)
    return options, solver
