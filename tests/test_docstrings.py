"""The public API documents itself: a docstring test in the spirit of python-control's
``doc/docstrings_test.py``.

Scope: every function and class named in ``lspump.__all__`` or in the ``__all__`` of a
subpackage (``lspump.model``, ``lspump.solve``, ...), and the public methods (no leading
underscore) of those classes that take arguments, including every result type's ``plot``,
``from_dict``, ``from_frame``, ``to_json``.

The rules (each test prints every offender, not just the first):

1. **Every argument is documented.** Each argument of the signature (``self``/``cls``
   excluded; ``*args``/``**kwargs`` included, documented as ``*args``/``**kwargs`` or without
   the stars) has an entry in a numpydoc ``Parameters`` section (``name : type`` lines, several
   names may share one entry: ``rtol, atol : float``). A class documents its constructor in the
   class docstring (``Parameters`` or, for a dataclass, ``Attributes``), or, for the fields of
   :class:`~lspump.model.parameters.Parameters`, in the field metadata (``description`` and
   ``unit``, what ``lspump params`` prints); result types are built
   by the library, not by users, so only their methods are checked. A method that overrides a
   base-class method with the same arguments and has no ``Parameters`` section of its own
   inherits the base class's documentation (``Result.from_dict`` documents ``d`` once for the
   29 result types).
2. **Every physical argument carries a unit in brackets.** An argument is *numeric* when its
   annotation or documented type is a real number or an array (``float``, ``array_like``,
   ``ndarray``; not ``bool``, and not ``int`` alone: an integer is a count or an index), or
   its default is a float. A numeric argument is *physical*
   when its name looks like a quantity of the model (``t``, ``t_*``, ``dt*``, ``T``, ``w_*``,
   ``omega*``, ``p_*``, ``A_*``, ``Q_*``, ``freq*``, ``*_time``, ``*period*``, ``*amplitude*``)
   or its description uses a physical word (time, duration, period, frequency, pressure, flow,
   area, displacement, position, stroke, speed, velocity, angle, force, torque, volume, power,
   energy, amplitude, length, temperature, viscosity, density). A physical argument's
   description contains a unit in brackets, e.g. ``[s]``, ``[Pa]``, ``[m³/s]``, ``[rad/s]``,
   ``[-]`` for a dimensionless number, ``[SI]`` or ``[units of x]`` for a vector or a quantity
   whose unit follows another argument. A range such as ``[1e-14, 0.1]`` (a comma inside) is
   not a unit.
3. **The model equations cite the thesis.** Every public function of
   :mod:`lspump.model.equations` that implements an equation names the equation, section,
   chapter, appendix or table of the thesis (``Eq. 4``, ``Eqs. 4-22``, ``Ch. 4.1``, ``App. B``,
   ``Table 2``); the bookkeeping functions (names, scales, checks) are listed in the test.
4. **Every result type, error and warning is public at the top level** (the registry of
   :mod:`lspump.results` imports the result types through ``lspump.__all__`` to read a saved
   document back; a user catches ``lspump.LspumpError``).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import lspump
from lspump.results import Result

SUBPACKAGES = sorted(m.name for m in pkgutil.iter_modules(lspump.__path__) if m.ispkg)

_SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}\s*$", re.M)


def _sections(doc: str) -> dict[str, str]:
    """The numpydoc sections of a cleaned docstring, by title."""
    out: dict[str, str] = {}
    heads = list(_SECTION.finditer(doc))
    for i, h in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        out[h.group(1).strip()] = doc[h.end() : end]
    return out


def documented(doc: str | None, titles=("Parameters", "Other Parameters")) -> dict[str, str]:
    """``{argument name: 'type line' + description}`` of the named sections of ``doc``."""
    entries: dict[str, str] = {}
    if not doc:
        return entries
    sections = _sections(inspect.cleandoc(doc))
    for title in titles:
        body = sections.get(title)
        if body is None:
            continue
        names: list[str] = []
        for line in body.splitlines():
            if not line.strip():
                continue
            if not line[:1].isspace():  # "name : type" or "a, b : type" or "name"
                head, _, typ = line.partition(" : ")
                names = [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
                for n in names:
                    entries[n] = typ.strip() + "\n"
            else:
                for n in names:
                    entries[n] += line.strip() + " "
    return entries


def _arguments(obj) -> list[inspect.Parameter]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # pragma: no cover - builtins
        return []
    return [p for n, p in sig.parameters.items() if n not in ("self", "cls")]


def _public_objects():
    """``(qualified name, object)`` of every public function and class, without duplicates."""
    seen: dict[int, tuple[str, object]] = {}
    modules = [lspump] + [importlib.import_module(f"lspump.{s}") for s in SUBPACKAGES]
    for mod in modules:
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                seen.setdefault(id(obj), (f"{mod.__name__}.{name}", obj))
    return sorted(seen.values(), key=lambda t: t[0])


def _base_doc(cls, name: str, args: list[str]):
    """The documentation of ``name`` in the nearest base class with the same arguments."""
    for base in cls.__mro__[1:]:
        meth = base.__dict__.get(name)
        if meth is None:
            continue
        func = meth.__func__ if isinstance(meth, (classmethod, staticmethod)) else meth
        if [p.name for p in _arguments(func)] == args:
            doc = documented(func.__doc__)
            if doc:
                return doc
    return {}


def _field_metadata(cls) -> dict[str, str]:
    """Dataclass fields documented by their metadata (``description`` and ``unit``, as every
    field of :class:`lspump.model.parameters.Parameters`: ``lspump params`` and
    :func:`~lspump.model.parameters.parameter_info` print them), in the form of a docstring
    entry."""
    out = {}
    for f in getattr(cls, "__dataclass_fields__", {}).values():
        md = f.metadata
        if md.get("description") and md.get("unit") is not None:
            out[f.name] = f"float\n{md['description']} [{md['unit'] or '-'}]"
    return out


def _targets():
    """``(name, callable, documentation)`` of everything rule 1 checks."""
    out = []
    done_methods: set[int] = set()
    for qual, obj in _public_objects():
        if inspect.isfunction(obj):
            out.append((qual, obj, documented(obj.__doc__)))
            continue
        cls = obj
        if not issubclass(cls, (Result, BaseException)) and cls.__init__ is not object.__init__:
            doc = documented(cls.__doc__, ("Parameters", "Attributes", "Other Parameters"))
            doc.update(_field_metadata(cls))
            out.append((qual, cls, doc))
        for mname, member in inspect.getmembers(cls):
            if mname.startswith("_") or not callable(member):
                continue
            raw = inspect.getattr_static(cls, mname)
            func = raw.__func__ if isinstance(raw, (classmethod, staticmethod)) else raw
            if not inspect.isfunction(func) or not func.__module__.startswith("lspump"):
                continue
            args = [p.name for p in _arguments(func)]
            if not args or id(func) in done_methods:
                continue
            done_methods.add(id(func))
            owner = next(c for c in cls.__mro__ if mname in c.__dict__)
            doc = documented(func.__doc__) or _base_doc(owner, mname, args)
            out.append((f"{owner.__module__}.{owner.__qualname__}.{mname}", func, doc))
    return out


def missing_arguments():
    """``{name: [undocumented arguments]}`` over the public API."""
    bad = {}
    for qual, obj, doc in _targets():
        miss = [p.name for p in _arguments(obj) if p.name not in doc]
        if miss:
            bad[qual] = miss
    return bad


_PHYSICAL_NAME = re.compile(
    r"^(t|T|dt\w*|t_\w+|w_\w+|omega\w*|p_\w+|A_\w+|Q_\w+|freq\w*|\w+_time|\w*period\w*|"
    r"\w*amplitude\w*)$"
)
_PHYSICAL_WORD = re.compile(
    r"\b(time|duration|period|frequency|pressure|flow|area|displacement|position|stroke|"
    r"speed|velocity|angle|force|torque|volume|power|energy|amplitude|length|temperature|"
    r"viscosity|density)s?\b",
    re.I,
)
_UNIT = re.compile(r"\[[^\],\[]+\]")
_NUMERIC = re.compile(r"\b(float|int|array_like|ArrayLike|ndarray|number|Real)\b")


def _numeric(p: inspect.Parameter, typ: str) -> bool:
    ann = p.annotation if isinstance(p.annotation, str) else getattr(p.annotation, "__name__", "")
    text = f"{ann} {typ}"
    if re.search(r"\bbool\b", text) and not re.search(r"\b(float|int)\b", text):
        return False
    if re.search(r"\bint\b", text) and not re.search(
        r"\b(float|array_like|ArrayLike|ndarray)\b", text
    ):
        return False  # an integer is a count or an index, never a physical quantity
    if _NUMERIC.search(text):
        return True
    d = p.default
    return isinstance(d, float)


def missing_units():
    """``{name: [physical arguments without a unit in brackets]}`` over the public API."""
    bad = {}
    for qual, obj, doc in _targets():
        miss = []
        for p in _arguments(obj):
            entry = doc.get(p.name)
            if entry is None:
                continue  # rule 1 reports it
            typ, _, desc = entry.partition("\n")
            if not _numeric(p, typ):
                continue
            if _PHYSICAL_NAME.match(p.name) or _PHYSICAL_WORD.search(desc):
                if not _UNIT.search(desc):
                    miss.append(p.name)
        if miss:
            bad[qual] = miss
    return bad


#: public functions of the equations module that implement no equation of the thesis: names,
#: scales, packing of constants, input checks, the CasADi back end (every other public function,
#: and every new one, must cite what it implements)
_BOOKKEEPING = {
    "state_names",
    "state_scale",
    "constants",
    "default_inputs",
    "check_state",
    "extension_constants",
    "casadi_ops",
}
_CITATION = re.compile(r"\b(Eqs?\.|Ch\.|Sec\.|Section|App\.|Appendix|Table)\s*[\dA-H]")


def _report(bad: dict[str, list[str]]) -> str:
    lines = [f"{len(bad)} public callables:"]
    lines += [f"  {k}: {', '.join(v)}" for k, v in sorted(bad.items())]
    return "\n".join(lines)


def test_every_argument_is_documented():
    """Rule 1: a ``Parameters`` entry for every argument of every public callable."""
    bad = missing_arguments()
    assert not bad, "undocumented arguments in " + _report(bad)


def test_every_physical_argument_has_a_unit():
    """Rule 2: ``[unit]`` (or ``[-]``) in the description of every physical argument."""
    bad = missing_units()
    assert not bad, "physical arguments without a [unit] in " + _report(bad)


def test_model_equations_cite_the_thesis():
    """Rule 3: every public function of the equations module names what it implements."""
    from lspump.model import equations

    bad = {}
    for name in equations.__all__:
        obj = getattr(equations, name)
        if name in _BOOKKEEPING or not inspect.isfunction(obj):
            continue
        if not _CITATION.search(obj.__doc__ or ""):
            bad[f"lspump.model.equations.{name}"] = ["no Eq./Ch./App./Table citation"]
    assert not bad, _report(bad)


def _all_result_types():
    for m in pkgutil.walk_packages(lspump.__path__, "lspump."):
        importlib.import_module(m.name)
    todo, found = list(Result.__subclasses__()), set()
    while todo:
        c = todo.pop()
        if c.__module__.startswith("lspump.") and c not in found:
            found.add(c)
            todo += c.__subclasses__()
    return found


def test_every_result_type_is_public_at_the_top_level():
    """Rule 4, and every top-level name resolves to the object its subpackage exports."""
    types = _all_result_types()
    assert len(types) >= 29
    missing = sorted(c.__name__ for c in types if c.__name__ not in lspump.__all__)
    assert not missing, f"result types missing from lspump.__all__: {missing}"
    for c in types:
        assert getattr(lspump, c.__name__) is c
    from lspump import errors

    missing = sorted(set(errors.__all__) - set(lspump.__all__))
    assert not missing, f"errors and warnings missing from lspump.__all__: {missing}"


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_subpackage_all_resolves(sub):
    """Every name a subpackage exports exists and is not private."""
    mod = importlib.import_module(f"lspump.{sub}")
    names = getattr(mod, "__all__", None)
    assert names, f"lspump.{sub} has no __all__"
    assert len(set(names)) == len(names), f"lspump.{sub}.__all__ repeats a name"
    for n in names:
        assert not n.startswith("_"), n
        assert getattr(mod, n) is not None, n


def test_the_checker_finds_what_it_should():
    """The rules on a hand-written docstring: a missing argument and a unitless time are
    reported, a documented pair with a unit is not."""

    def f(t_end, rtol, n, flag=False):
        """Something.

        Parameters
        ----------
        t_end : float
            End time, > 0.
        rtol, atol : float
            Relative tolerance [-].
        flag : bool
            A switch.
        """

    doc = documented(f.__doc__)
    assert set(doc) == {"t_end", "rtol", "atol", "flag"}
    assert [p.name for p in _arguments(f) if p.name not in doc] == ["n"]
    p = {q.name: q for q in _arguments(f)}
    assert _numeric(p["t_end"], "float") and not _numeric(p["flag"], "bool")
    assert not _UNIT.search(doc["t_end"]) and _UNIT.search(doc["rtol"])
    assert not _UNIT.search("in [1e-14, 0.1]") and _UNIT.search("[m³/s]")
