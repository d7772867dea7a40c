"""A second report reuses what the first one drew and executed, and only that: the same files from the cache, an
edited notebook executed again, a failing notebook never stored."""

from __future__ import annotations

import nbformat
import pytest

from teleop_analysis import cache
from teleop_analysis.cli import tasks


@pytest.fixture
def out(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    folder = tmp_path / "report"
    (folder / "figures").mkdir(parents=True)
    return folder


def test_a_figure_is_drawn_once_and_copied_back_the_same_bytes(out, monkeypatch):
    kind, name, result, _ = tasks.run_task("figure", "kinematics_convergence", str(out))
    assert (kind, name, result) == ("figure", "kinematics_convergence", "drew")
    drawn = {p.name: p.read_bytes() for p in (out / "figures").iterdir()}
    assert sorted(drawn) == ["kinematics_convergence.pdf", "kinematics_convergence.png"]
    for p in (out / "figures").iterdir():
        p.unlink()

    def no_drawing(*args, **kwargs):
        raise AssertionError("the figure was drawn again")

    monkeypatch.setattr("teleop_analysis.report.draw_figure", no_drawing)
    assert tasks.run_task("figure", "kinematics_convergence", str(out))[2] == "cached"
    assert {p.name: p.read_bytes() for p in (out / "figures").iterdir()} == drawn


def _notebook(path, text):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(f"print({text!r})")]
    nbformat.write(nb, path)
    return path


def test_a_notebook_page_is_reused_until_the_notebook_changes(out, tmp_path):
    path = _notebook(tmp_path / "01_tiny.ipynb", "first words")
    first = tasks.run_task("notebook", str(path), str(out), "jupyter")[2]
    assert first.error is None and first.kernel == "jupyter" and "first words" in first.html.read_text()
    again = tasks.run_task("notebook", str(path), str(out), "jupyter")[2]
    assert again.kernel == "cache" and again.html.read_bytes() == first.html.read_bytes()
    _notebook(path, "edited words")
    edited = tasks.run_task("notebook", str(path), str(out), "jupyter")[2]
    assert edited.kernel == "jupyter" and "edited words" in edited.html.read_text()


def test_a_failing_notebook_is_not_stored(out, tmp_path):
    path = tmp_path / "02_failing.ipynb"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("raise RuntimeError('the solver did not converge')")]
    nbformat.write(nb, path)
    for _ in range(2):  # executed both times: a failure may not repeat (a time-out, a full disk)
        page = tasks.run_task("notebook", str(path), str(out), "jupyter")[2]
        assert page.kernel == "jupyter" and "the solver did not converge" in page.error
    assert not list((tmp_path / "cache").glob("notebook.02_failing.*"))
