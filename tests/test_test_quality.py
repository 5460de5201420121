"""The test suite's own honesty, checked on its source with ``ast`` (every ``tests/**/*.py``):

(a) no ``assert`` compares a value with itself (``assert x == x``, ``assert f(a) ==
    pytest.approx(f(a))``, ``np.testing.assert_allclose(a, a)``: both sides textually identical);
(b) every ``def test_*`` checks something: an ``assert``, ``pytest.raises`` / ``warns`` /
    ``fail`` / ``deprecated_call``, ``warnings.simplefilter("error")`` (no warning may be
    raised), a call of an ``assert_*`` function (``np.testing``,
    pandas), or a call of a helper defined in the test files (``tests/helpers.py``,
    ``conftest.py``, the module itself, a nested function) that itself checks something, also
    when a fixture hands that helper out (``cli_error``);
(c) no wall-clock value (``time.time()``, ``time.perf_counter()``, ``time.monotonic()`` and
    their ``_ns`` forms) reaches an ``assert``: speed targets live in ``benchmarks/``.

Each offender is reported as ``file:line``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
CLOCKS = {"time", "perf_counter", "monotonic", "time_ns", "perf_counter_ns", "monotonic_ns"}
CHECK_CALLS = {"raises", "warns", "fail", "deprecated_call"}  # pytest.<name>


def _test_files() -> list[Path]:
    return sorted(p for p in TESTS.rglob("*.py") if "__pycache__" not in p.parts)


def _parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def _where(path: Path, node: ast.AST) -> str:
    shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
    return f"{shown}:{getattr(node, 'lineno', 0)}"


def _name(func: ast.AST) -> str:
    """The called name: ``f`` for ``f(...)``, ``attr`` for ``a.b.attr(...)``."""
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return ""


# ------------------------------------------------------------------ (a) self-comparisons
def _unwrap_approx(node: ast.AST) -> ast.AST:
    if isinstance(node, ast.Call) and _name(node.func) == "approx" and node.args:
        return node.args[0]
    return node


def self_comparisons(path: Path, tree: ast.AST | None = None) -> list[str]:
    tree = tree if tree is not None else _parse(path)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assert) and isinstance(node.test, ast.Compare):
            sides = [node.test.left, *node.test.comparators]
            dumps = [ast.dump(_unwrap_approx(s)) for s in sides]
            if any(a == b for a, b in zip(dumps, dumps[1:])):
                bad.append(_where(path, node))
        elif isinstance(node, ast.Call) and _name(node.func).startswith("assert_"):
            if len(node.args) >= 2 and ast.dump(node.args[0]) == ast.dump(node.args[1]):
                bad.append(_where(path, node))
    return sorted(bad, key=lambda w: int(w.rsplit(":", 1)[1]))


# ------------------------------------------------------------------ (b) assertion-free tests
def _functions(tree: ast.AST):
    return [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _is_fixture(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if _name(target) == "fixture":
            return True
    return False


def _direct_check(fn: ast.AST, helpers: set[str]) -> bool:
    """Does ``fn``'s body (nested functions and lambdas included) check something?"""
    for node in ast.walk(fn):
        if isinstance(node, ast.Assert):
            return True
        if isinstance(node, ast.Call):
            if isinstance(node.func, ast.Subscript):  # CHECKS[name](...): a table of helpers
                if _name(node.func.value) in helpers:
                    return True
                continue
            n = _name(node.func)
            if n.startswith("assert_") or n in helpers:
                return True
            if n in CHECK_CALLS and isinstance(node.func, ast.Attribute):
                if _name(node.func.value) == "pytest":
                    return True
            # warnings.simplefilter("error") / filterwarnings("error"): "no warning" is checked
            if n in ("simplefilter", "filterwarnings") and node.args:
                if isinstance(node.args[0], ast.Constant) and node.args[0].value == "error":
                    return True
    return False


def checking_helpers(trees: dict[Path, ast.Module]) -> set[str]:
    """Names of the functions defined in the test files that check something (transitively),
    and of the fixtures that return such a function."""
    fns = [fn for tree in trees.values() for fn in _functions(tree)]
    helpers: set[str] = set()
    changed = True
    while changed:
        changed = False
        for fn in fns:
            if fn.name in helpers or fn.name.startswith("test_"):
                continue
            hit = _direct_check(fn, helpers) and not _is_fixture(fn)
            if _is_fixture(fn):  # a fixture handing out a checking helper
                for node in ast.walk(fn):
                    if isinstance(node, ast.Return) and isinstance(node.value, ast.Name):
                        hit = hit or node.value.id in helpers
            if hit:
                helpers.add(fn.name)
                changed = True
    # a module-level table of helpers, e.g. ``CHECKS = {n: f for n, f in globals() if
    # n.startswith("check_")}``: a checking table when every function it can hold checks
    for tree in trees.values():
        defs = [f.name for f in tree.body if isinstance(f, ast.FunctionDef)]
        for node in tree.body:
            if not (isinstance(node, ast.Assign) and len(node.targets) == 1):
                continue
            target = _name(node.targets[0])
            prefixes = [
                c.value
                for c in ast.walk(node.value)
                if isinstance(c, ast.Constant) and isinstance(c.value, str)
            ]
            members = [d for d in defs if any(p and d.startswith(p) for p in prefixes)]
            members += [
                n.id for n in ast.walk(node.value) if isinstance(n, ast.Name) and n.id in defs
            ]
            if target and members and all(m in helpers for m in members):
                helpers.add(target)
    return helpers


def unchecked_tests(trees: dict[Path, ast.Module]) -> list[str]:
    helpers = checking_helpers(trees)
    bad = []
    for path, tree in trees.items():
        for fn in tree.body:
            if isinstance(fn, ast.ClassDef):
                members = [m for m in fn.body if isinstance(m, ast.FunctionDef)]
            else:
                members = [fn] if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) else []
            for m in members:
                if m.name.startswith("test_") and not _direct_check(m, helpers):
                    bad.append(f"{_where(path, m)} {m.name}")
    return bad


# ------------------------------------------------------------------ (c) clocks in asserts
def _is_clock_call(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr in CLOCKS
        and _name(node.func.value) == "time"
    ) or (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in CLOCKS)


def _root(node: ast.AST) -> str | None:
    """The variable an assignment target or a mutated object belongs to (``a`` of ``a[k].b``)."""
    while isinstance(node, (ast.Subscript, ast.Attribute, ast.Starred)):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def _scope_nodes(scope: ast.AST):
    """The nodes of one scope: its body, without descending into nested functions."""
    todo = list(ast.iter_child_nodes(scope))
    while todo:
        node = todo.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            todo.extend(ast.iter_child_nodes(node))


def clock_asserts(path: Path, tree: ast.Module | None = None) -> list[str]:
    """Asserts that use a wall-clock value. Taint flows from the clock calls through
    assignments, loops, ``x.append(...)``-style calls and functions returning a tainted value;
    a name is tainted in its function, or everywhere when it is a module-level global."""
    tree = tree if tree is not None else _parse(path)
    imports_time = any(
        (isinstance(n, ast.Import) and any(a.name == "time" for a in n.names))
        or (isinstance(n, ast.ImportFrom) and n.module == "time")
        for n in ast.walk(tree)
    )
    if not imports_time:  # no clock to read
        return []
    clock_imports = {
        a.asname or a.name
        for n in ast.walk(tree)
        if isinstance(n, ast.ImportFrom) and n.module == "time"
        for a in n.names
        if a.name in CLOCKS
    }
    module_names = {
        e.id
        for n in tree.body
        if isinstance(n, (ast.Assign, ast.AnnAssign))
        for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
        for e in ast.walk(t)
        if isinstance(e, ast.Name)
    }
    scopes: list[ast.AST] = [tree, *_functions(tree)]
    local: dict[int, set[str]] = {id(s): set() for s in scopes}
    tainted_global: set[str] = set()
    timing_functions: set[str] = set()

    def dirty(expr: ast.AST, names: set[str]) -> bool:
        for n in ast.walk(expr):
            if _is_clock_call(n) and (
                isinstance(n.func, ast.Attribute) or _name(n.func) in clock_imports
            ):
                return True
            if isinstance(n, ast.Name) and (n.id in names or n.id in tainted_global):
                return True
            if isinstance(n, ast.Call) and _name(n.func) in timing_functions:
                return True
        return False

    changed = True
    while changed:
        changed = False
        for scope in scopes:
            mine = local[id(scope)]
            for node in _scope_nodes(scope):
                hit: list[str | None] = []
                if isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)) and node.value:
                    if dirty(node.value, mine):
                        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                        hit += [_root(t) for t in targets]
                elif isinstance(node, (ast.For, ast.comprehension)) and dirty(node.iter, mine):
                    hit += [e.id for e in ast.walk(node.target) if isinstance(e, ast.Name)]
                elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                    if any(dirty(a, mine) for a in node.args):  # lst.append(t), d.update(...)
                        hit.append(_root(node.func.value))
                for n in hit:
                    if not n:
                        continue
                    where = tainted_global if n in module_names else mine
                    if n not in where:
                        where.add(n)
                        changed = True
            if isinstance(scope, (ast.FunctionDef, ast.AsyncFunctionDef)):
                rets = [r for r in _scope_nodes(scope) if isinstance(r, ast.Return) and r.value]
                if scope.name not in timing_functions and any(dirty(r.value, mine) for r in rets):
                    timing_functions.add(scope.name)
                    changed = True
    return sorted(
        (
            _where(path, n)
            for s in scopes
            for n in _scope_nodes(s)
            if isinstance(n, ast.Assert) and dirty(n.test, local[id(s)])
        ),
        key=lambda w: int(w.rsplit(":", 1)[1]),
    )


# ------------------------------------------------------------------ the tests
@pytest.fixture(scope="module")
def trees() -> dict[Path, ast.Module]:
    files = _test_files()
    assert len(files) > 50, files  # the walk found the suite (never an empty loop)
    return {p: _parse(p) for p in files}


def test_no_assert_compares_a_value_with_itself(trees):
    bad = [w for p, t in trees.items() for w in self_comparisons(p, t)]
    assert not bad, "asserts comparing a value with itself:\n" + "\n".join(bad)


def test_every_test_function_checks_something(trees):
    n_tests = sum(
        isinstance(f, ast.FunctionDef) and f.name.startswith("test_")
        for t in trees.values()
        for f in ast.walk(t)
    )
    assert n_tests > 300
    bad = unchecked_tests(trees)
    assert not bad, "test functions without any assert or pytest check:\n" + "\n".join(bad)


def test_no_wall_clock_value_in_an_assert(trees):
    bad = [w for p, t in trees.items() for w in clock_asserts(p, t)]
    assert not bad, "wall-clock values in asserts (move them to benchmarks/):\n" + "\n".join(bad)


# ------------------------------------------------------------------ the checker on known cases
def test_the_checker_catches_each_kind(tmp_path):
    f = tmp_path / "test_bad.py"
    f.write_text(
        "import time, statistics\nimport numpy as np, pytest\n"
        "def test_a(x):\n    assert x == x\n"
        "def test_b(x):\n    assert f(x) == pytest.approx(f(x))\n"
        "def test_c(x):\n    np.testing.assert_allclose(g(x), g(x))\n"
        "def test_d():\n    y = 1\n"
        "def test_e():\n    t0 = time.perf_counter()\n    dt = time.perf_counter() - t0\n"
        "    assert dt < 1\n"
        "def _lap():\n    t0 = time.monotonic()\n    return time.monotonic() - t0\n"
        "def test_f():\n    lat = []\n    lat.append(_lap())\n"
        "    assert statistics.median(lat) < 0.5\n"
        "_T = {}\ndef test_g():\n    _T['a'] = time.time()\ndef test_h():\n"
        "    assert sum(_T.values()) < 120\n"
    )
    tree = _parse(f)
    assert [w.rsplit(":", 1)[1] for w in self_comparisons(f, tree)] == ["4", "6", "8"]
    assert [w.rsplit(":", 1)[1] for w in clock_asserts(f, tree)] == ["14", "21", "26"]
    assert [w.split()[1] for w in unchecked_tests({f: tree})] == ["test_d", "test_g"]


def test_the_checker_accepts_delegation_and_honest_comparisons(tmp_path):
    f = tmp_path / "test_good.py"
    f.write_text(
        "import time, pytest\n"
        "def _check_pair(a, b):\n    assert a == b\n"
        "def helper(a):\n    _check_pair(a, a + 0)\n"
        "@pytest.fixture\ndef checker():\n    return helper\n"
        "def test_a(checker):\n    checker(1)\n"
        "def test_b():\n    helper(2)\n"
        "def test_c():\n    with pytest.raises(ValueError):\n        int('x')\n"
        "def test_d(x):\n    assert f(x) == f(x + 1)\n"
        "def test_e():\n    t = time.perf_counter()\n    assert isinstance(t, float) or True\n"
        "    n = 3\n    assert n == 3\n"
        "def test_f():\n    t = 0.5\n    assert t < 1\n"
    )
    tree = _parse(f)
    assert self_comparisons(f, tree) == []
    assert unchecked_tests({f: tree}) == []
    # test_e asserts on the clock's value: caught, and only that line
    assert [w.rsplit(":", 1)[1] for w in clock_asserts(f, tree)] == ["20"]
