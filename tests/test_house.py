"""House rules the linter does not state: modules stay small enough to read (STYLE.md: split at about 1000 lines).

Line length, unused names and the complexity of each function are `ruff check`'s (pyproject.toml ``[tool.ruff]``,
run by ``make lint`` before ``make test``); the length of a module is checked here, where it can name the offenders.
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_MODULE_LINES = 1000


def _lines(path: Path) -> int:
    return len(path.read_text(encoding="utf-8").splitlines())


def test_every_module_of_the_package_is_at_most_1000_lines():
    modules = sorted((ROOT / "teleop_analysis").rglob("*.py"))
    assert len(modules) > 50, "the package's modules were not found"
    long = {str(p.relative_to(ROOT)): n for p in modules if (n := _lines(p)) > MAX_MODULE_LINES}
    assert not long, (f"modules over {MAX_MODULE_LINES} lines (split them by responsibility): "
                      + ", ".join(f"{name} ({n})" for name, n in sorted(long.items())))


def test_the_length_check_names_an_offender(tmp_path):
    # the rule itself: a module one line over the limit is counted as such, one at the limit is not
    over, at = tmp_path / "over.py", tmp_path / "at.py"
    over.write_text("x = 1\n" * (MAX_MODULE_LINES + 1))
    at.write_text("x = 1\n" * MAX_MODULE_LINES)
    assert _lines(over) == MAX_MODULE_LINES + 1 > MAX_MODULE_LINES >= _lines(at)


def test_every_benchmark_and_script_compiles():
    """The benchmarks run on demand, never in the suite: at least each must compile, the compiler's own checks
    included (a ``global`` declared after its name is used is a SyntaxError that the parser and the linter miss)."""
    scripts = sorted((ROOT / "benchmarks").glob("*.py")) + sorted((ROOT / "derivations").glob("*.py"))
    assert scripts, "no benchmark found"
    for path in scripts:
        compile(path.read_text(), str(path), "exec")  # raises SyntaxError, naming the file and line


def test_the_compile_check_catches_a_late_global(tmp_path):
    import pytest

    with pytest.raises(SyntaxError, match="used prior to global declaration"):
        compile("X = 1\ndef f():\n    print(X)\n    global X\n", "late.py", "exec")
