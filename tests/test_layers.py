"""The floors of the package, declared once here, enforced on every import, however it is written.

A module may import its own floor or a lower one, never a higher one, and no two modules and no two packages may
import each other through any chain. What counts as an import: ``import`` and ``from ... import`` anywhere (inside
functions too), the names of a lazy package's ``_EXPORTS`` map (each a submodule of it), ``import_module`` and
``find_spec`` of a literal name. The package root is the front door: it is the top floor (the user's vocabulary,
imported lazily) and no module imports it. The model floor is sympy only, and its modules, imported in a fresh
interpreter, load no numeric library through any chain. The README's table of floors quotes `FLOORS`. Each rule has
a self-test on a fake package with that one violation.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

FLOORS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("teleop_analysis._version", "teleop_analysis._lazy", "teleop_analysis.claims", "teleop_analysis.files",
              "teleop_analysis.cache", "teleop_analysis.limits",
              "teleop_analysis.recheck", "teleop_analysis.certificates")),
    ("scenario", ("teleop_analysis.scenario",)),
    ("model", ("teleop_analysis.model",)),
    ("codegen", ("teleop_analysis.codegen",)),
    ("numerics: kernels", ("teleop_analysis.spectrum", "teleop_analysis.engines", "teleop_analysis.closed_form",
                           "teleop_analysis.scaled_law")),
    ("numerics: solvers", ("teleop_analysis.certify", "teleop_analysis.lk", "teleop_analysis.unicycle",
                           "teleop_analysis.section3", "teleop_analysis.sim")),
    ("numerics: the paper's runs", ("teleop_analysis.section4", "teleop_analysis.section5",
                                    "teleop_analysis.enclose")),
    ("numerics: beyond the paper", ("teleop_analysis.varying_delay", "teleop_analysis.frequency")),
    ("figures and report", ("teleop_analysis.figures", "teleop_analysis.report", "teleop_analysis.derivations")),
    ("cli", ("teleop_analysis.cli",)),
    ("root", ("teleop_analysis",)),
]
"""Floors, lowest first, and the modules (prefixes) on each. The root matches only ``teleop_analysis`` itself."""

SYMPY_ONLY = ("teleop_analysis.model",)
"""Modules that hold sympy expressions only: no numeric library may be imported there, directly or through a chain."""
NUMERIC_LIBRARIES = ("numpy", "scipy", "casadi", "matplotlib", "flint", "cvxpy")
EXTRA = {"teleop_analysis.derivations": ROOT / "derivations"}


def _module_name(path: Path, package_root: Path, extra: dict[str, Path]) -> str:
    for name, folder in extra.items():
        if folder in path.parents:
            rel = path.relative_to(folder).with_suffix("")
            return ".".join([name, *rel.parts]).removesuffix(".__init__")
    rel = path.relative_to(package_root.parent).with_suffix("")
    return ".".join(rel.parts).removesuffix(".__init__")


def modules(package_root: Path, extra: dict[str, Path] | None = None) -> dict[str, Path]:
    """Every module of the package (and of `extra` folders mapped into it), by dotted name."""
    extra = extra or {}
    files = list(package_root.rglob("*.py"))
    for folder in extra.values():
        files += list(folder.rglob("*.py"))
    return {_module_name(p, package_root, extra): p for p in sorted(files)}


def _literal(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def imports(name: str, path: Path, known: set[str]) -> list[tuple[str, int]]:
    """``(imported module, line)`` for every import in `path` of a module in `known`: statements (relative ones
    resolved), the values of an ``_EXPORTS`` map, and ``import_module`` / ``find_spec`` of a literal name."""
    tree = ast.parse(path.read_text(), str(path))
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rsplit(".", 1)[0]
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[: len(base) - node.level + 1]
                mod = ".".join(parent + ([node.module] if node.module else []))
            else:
                mod = node.module
            for a in node.names:  # `from pkg import sub` imports the submodule pkg.sub
                sub = f"{mod}.{a.name}"
                out.append((sub if sub in known else mod, node.lineno))
        elif isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id in ("_EXPORTS", "_MODULES")
                                                  for t in node.targets) and isinstance(node.value, ast.Dict):
            # a lazy package: `_MODULES` maps each submodule it imports on first use to its names (the keys),
            # `_EXPORTS` each name to its submodule (the values)
            mods = node.value.keys if node.targets[0].id == "_MODULES" else node.value.values
            for v in mods:
                if _literal(v) is not None:
                    out.append((f"{package}.{_literal(v)}", node.lineno))
        elif isinstance(node, ast.Call) and node.args and _literal(node.args[0]) is not None:
            func = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
            if func in ("import_module", "find_spec"):
                target = _literal(node.args[0])
                if target.startswith("."):
                    level = len(target) - len(target.lstrip("."))
                    target = ".".join(base[: len(base) - level + 1] + [target.lstrip(".")])
                out.append((target, node.lineno))
    return [(m, line) for m, line in out if m in known or any(m.startswith(k + ".") for k in known)]


def floor_of(name: str) -> tuple[int, str] | None:
    """The floor (index, name) of the module `name`: the longest declared prefix (the root only by its own name)."""
    best = None
    for i, (floor, prefixes) in enumerate(FLOORS):
        for p in prefixes:
            if name == p or (name.startswith(p + ".") and floor != "root"):
                if best is None or len(p) > best[2]:
                    best = (i, floor, len(p))
    return None if best is None else best[:2]


def _unit(name: str) -> str:
    """The package (or top-level module) a module belongs to: ``teleop_analysis.sim.methods.rk4`` -> ``...sim``."""
    return ".".join(name.split(".")[:2])


def check(package_root: Path, extra: dict[str, Path] | None = None) -> list[str]:
    """Every broken rule of the package at `package_root`: upward imports, imports of the root, cycles between
    modules and between packages, numerics in sympy floors (direct imports)."""
    mods = modules(package_root, extra)
    known = set(mods)
    root = package_root.name
    problems, graph, units = [], {}, {}
    for name, path in mods.items():
        mine = floor_of(name)
        if mine is None:
            problems.append(f"{name} is on no floor: add it to FLOORS in tests/test_layers.py")
            continue
        graph[name] = set()
        for target, line in imports(name, path, known):
            target = next((m for m in sorted(known, key=len, reverse=True) if target == m or
                           target.startswith(m + ".")), target)
            if target == name:
                continue
            graph[name].add(target)
            if _unit(target) != _unit(name) and target != root:
                units.setdefault(_unit(name), {}).setdefault(_unit(target), (name, target, path.name, line))
            if target == root and name != root:
                problems.append(f"{name} imports the package root {root} at {path.name}:{line}: the root is the "
                                "top floor (take the name from the module that defines it, e.g. _version)")
                continue
            theirs = floor_of(target)
            if theirs is not None and theirs[0] > mine[0]:
                problems.append(f"{name} (floor {mine[1]}) imports {target} (floor {theirs[1]}, higher) at "
                                f"{path.name}:{line}")
        if name.startswith(SYMPY_ONLY):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                    [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
                bad = [n for n in names if n.split(".")[0] in NUMERIC_LIBRARIES]
                if bad:
                    problems.append(f"{name} (floor {mine[1]}, sympy only) imports {', '.join(bad)} at "
                                    f"{path.name}:{node.lineno}")
    for cycle in _cycles(graph):
        floors = ", ".join(f"{m} ({floor_of(m)[1]})" for m in cycle)
        problems.append(f"import cycle: {' -> '.join(cycle + [cycle[0]])}; modules and floors: {floors}")
    for cycle in _cycles({u: set(t) for u, t in units.items()}):
        links = "; ".join(f"{units[a][b][0]} imports {units[a][b][1]} ({units[a][b][2]}:{units[a][b][3]})"
                          for a, b in zip(cycle, cycle[1:] + cycle[:1]) if b in units.get(a, {}))
        problems.append(f"package cycle: {' -> '.join(cycle + [cycle[0]])} ({links})")
    return problems


def loaded_numerics(package_root: Path, module: str) -> list[str]:
    """The numeric libraries a fresh interpreter has loaded after ``import module`` (from `package_root`'s parent)."""
    code = (f"import sys; sys.path.insert(0, {str(package_root.parent)!r}); import {module}; "
            f"print(' '.join(m for m in {NUMERIC_LIBRARIES!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.split()


def _cycles(graph: dict[str, set]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), each as one cycle through them."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(_ordered(sorted(comp), graph))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _ordered(comp: list[str], graph: dict[str, set]) -> list[str]:
    """The component's nodes along one cycle through them (a walk inside the component), for the message."""
    path, seen = [comp[0]], {comp[0]}
    while True:
        nxt = next((w for w in sorted(graph.get(path[-1], ())) if w in comp and w not in seen), None)
        if nxt is None:
            return path + [w for w in comp if w not in seen]
        path.append(nxt)
        seen.add(nxt)


# ------------------------------------------------------------------------------------------------- the package
def test_the_package_keeps_its_floors_and_has_no_import_cycle():
    problems = check(ROOT / "teleop_analysis", EXTRA)
    assert not problems, "\n".join(problems)


def test_the_model_loads_no_numeric_library_through_any_chain():
    model = sorted(m for m in modules(ROOT / "teleop_analysis") if m.startswith(SYMPY_ONLY))
    # sympy's own integers may come from python-flint (its ground types where flint is installed): that is sympy's
    # choice, not an import of the model's, so what a bare `import sympy` loads is left out
    own = loaded_numerics(ROOT / "teleop_analysis", "sympy")
    assert not {"numpy", "scipy"} & set(own), f"sympy alone loads {own}"
    loaded = [m for m in loaded_numerics(ROOT / "teleop_analysis", "; import ".join(model)) if m not in own]
    assert loaded == [], f"importing the model loads {loaded}: the model (and what it imports) must be sympy only"


def test_the_readme_quotes_the_floors():
    text = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| (\d+) \| ([^|]+) \| ([^|]+) \|$", text, flags=re.M)
    assert [int(n) for n, _, _ in rows] == list(range(len(rows))), "the floors are numbered from 0, in order"
    assert rows, "README.md has no table of floors (| n | floor | modules |)"
    quoted = [(floor.strip(), tuple(m.strip().strip("`") for m in mods.split(","))) for _, floor, mods in rows]
    assert quoted == [(f, tuple(p.removeprefix("teleop_analysis.") if p != "teleop_analysis" else p for p in ps))
                      for f, ps in FLOORS], "README's table of floors differs from FLOORS in tests/test_layers.py"


@pytest.mark.parametrize("name,floor", [("teleop_analysis.sim.methods.rk4", "numerics: solvers"),
                                        ("teleop_analysis.scenario.system", "scenario"),
                                        ("teleop_analysis.derivations.section4", "figures and report"),
                                        ("teleop_analysis", "root"), ("teleop_analysis.unlisted", None)])
def test_floor_of(name, floor):
    assert (floor_of(name) or (None, None))[1] == floor


# ------------------------------------------------------------------------------- one self-test per violation
def _fake_package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "teleop_analysis"
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    for folder in {p.parent for p in root.rglob("*.py")} | {root}:
        (folder / "__init__.py").touch()
    return root


def test_an_upward_import_is_caught_naming_both_modules_and_floors(tmp_path):
    root = _fake_package(tmp_path, {"model/kinematics.py": "def f():\n    from ..sim import simulate\n",
                                    "sim/run.py": "x = 1\n"})
    assert any(re.search(r"teleop_analysis\.model\.kinematics \(floor model\) imports teleop_analysis\.sim "
                         r"\(floor numerics: solvers, higher\)", p) for p in check(root)), check(root)


def test_a_module_cycle_and_a_numeric_import_in_the_model_are_caught(tmp_path):
    root = _fake_package(tmp_path, {"sim/a.py": "from .b import x\n", "sim/b.py": "def g():\n    from . import a\n",
                                    "model/dde.py": "import numpy as np\n"})
    problems = check(root)
    assert any("import cycle: teleop_analysis.sim.a -> teleop_analysis.sim.b -> teleop_analysis.sim.a" in p
               for p in problems), problems
    assert any("teleop_analysis.model.dde (floor model, sympy only) imports numpy" in p for p in problems), problems


def test_an_import_through_a_lazy_exports_map_is_seen(tmp_path):
    root = _fake_package(tmp_path, {"scenario/__init__.py": "_MODULES = {'hidden': ('simulate',)}\n",
                                    "scenario/hidden.py": "from ..sim import run\n", "sim/run.py": "x = 1\n",
                                    "claims.py": "from .scenario import hidden\n"})
    problems = check(root)
    assert any("teleop_analysis.scenario.hidden (floor scenario) imports teleop_analysis.sim.run" in p
               for p in problems), problems
    lazy = _fake_package(tmp_path / "b", {"model/__init__.py": "_EXPORTS = {'simulate': '..sim.run'}\n"
                                          "def f():\n    import importlib\n    "
                                          "importlib.import_module('teleop_analysis.sim.run')\n",
                                          "sim/run.py": "x = 1\n"})
    assert any("teleop_analysis.model (floor model) imports teleop_analysis.sim.run" in p for p in check(lazy)), \
        check(lazy)


def test_a_name_given_by_string_to_find_spec_is_an_import(tmp_path):
    root = _fake_package(tmp_path, {"cache.py": "import importlib.util\n"
                                                "importlib.util.find_spec('teleop_analysis.cli.main')\n",
                                    "cli/main.py": "x = 1\n"})
    assert any("teleop_analysis.cache (floor base) imports teleop_analysis.cli.main (floor cli, higher)" in p
               for p in check(root)), check(root)


def test_importing_the_root_from_below_is_caught(tmp_path):
    root = _fake_package(tmp_path, {"__init__.py": "__version__ = '0'\n_EXPORTS = {'Study': 'sim.study'}\n",
                                    "sim/study.py": "from .. import __version__\n"})
    problems = check(root)
    assert any("teleop_analysis.sim.study imports the package root teleop_analysis" in p for p in problems), problems
    assert not any(p.startswith("teleop_analysis (floor root)") for p in problems), "the root may import any floor"


def test_a_cycle_between_packages_without_a_module_cycle_is_caught(tmp_path):
    root = _fake_package(tmp_path, {"sim/a.py": "from ..spectrum import c\n", "spectrum/c.py": "x = 1\n",
                                    "spectrum/d.py": "from ..sim import b\n", "sim/b.py": "x = 1\n"})
    problems = check(root)
    assert any("package cycle:" in p and "teleop_analysis.sim" in p and "teleop_analysis.spectrum" in p
               for p in problems), problems


def test_the_numerics_floors_are_ordered(tmp_path):
    root = _fake_package(tmp_path, {"spectrum/roots.py": "from ..sim import run\n", "sim/run.py": "x = 1\n"})
    assert any("(floor numerics: kernels) imports teleop_analysis.sim.run (floor numerics: solvers, higher)" in p
               for p in check(root)), check(root)


def test_a_module_on_no_floor_is_caught(tmp_path):
    root = _fake_package(tmp_path, {"stray.py": "x = 1\n"})
    assert any("teleop_analysis.stray is on no floor" in p for p in check(root)), check(root)


def test_a_numeric_library_loaded_through_a_chain_is_caught(tmp_path):
    root = _fake_package(tmp_path, {"scenario/graph.py": "import json as numpy_free\nimport fractions\n",
                                    "scenario/matrices.py": "import numpy\n",
                                    "model/network.py": "from ..scenario import matrices\n"})
    assert "numpy" in loaded_numerics(root, "teleop_analysis.model.network")
    assert "numpy" not in loaded_numerics(root, "teleop_analysis.scenario.graph")


def test_the_scenario_floor_loads_no_numeric_library():
    """Scenarios are data: schema, parsing and validation in the standard library and sympy. The numbers of a
    time-varying delay are the simulator's (`teleop_analysis.sim.delay_signal`); only `LinearDelaySystem.to_float`
    imports numpy, when called."""
    scenario = sorted(m for m in modules(ROOT / "teleop_analysis") if m.startswith("teleop_analysis.scenario"))
    own = loaded_numerics(ROOT / "teleop_analysis", "sympy")
    loaded = [m for m in loaded_numerics(ROOT / "teleop_analysis", "; import ".join(scenario)) if m not in own]
    assert loaded == [], f"importing the scenario floor loads {loaded}: a scenario is data"
