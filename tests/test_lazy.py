"""Packages import a name's module when the name is first asked for, and only then."""

import subprocess
import sys

import pytest


def _fresh(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    return done.stdout.strip()


def test_a_name_imports_its_module_on_first_use_and_only_it():
    out = _fresh("import sys, teleop_analysis.scenario as s\n"
                 "before = 'teleop_analysis.scenario.loader' in sys.modules\n"
                 "g = s.paper_graph(3)\n"
                 "print(before, 'teleop_analysis.scenario.graph' in sys.modules, "
                 "'teleop_analysis.scenario.loader' in sys.modules, 'paper_graph' in vars(s))")
    assert out == "False True False True", "the graph's module alone, and the name kept for the next lookup"


@pytest.mark.parametrize("package", ["teleop_analysis", "teleop_analysis.lk", "teleop_analysis.scenario",
                                     "teleop_analysis.sim"])
def test_every_exported_name_resolves_submodules_too_and_unknown_names_fail(package):
    import importlib

    mod = importlib.import_module(package)
    for name in mod.__all__:
        assert getattr(mod, name) is not None and name in dir(mod)
    if package == "teleop_analysis.sim":
        assert mod.methods.__name__ == "teleop_analysis.sim.methods", "a submodule by attribute, as before"
    with pytest.raises(AttributeError, match=f"module '{package}' has no attribute 'no_such_name'"):
        mod.no_such_name
