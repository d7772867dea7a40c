"""The enclosure certificate and its standalone re-checker: a true file is accepted and re-proves the statement;
every forged file (a broken remainder bound first) is refused in one line naming the premise that fails."""

import ast
import copy
import gzip
import json
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from teleop_analysis.recheck import enclosure as recheck
from teleop_analysis.certificates import read as read_certificate
from teleop_analysis.certificates import write as write_certificate
from teleop_analysis.enclose.certificate import linear_document
from teleop_analysis.enclose.linear import enclose_linear
from teleop_analysis.model.linear_network import linear_network_model
from teleop_analysis.scenario.graph import paper_graph

RECHECK = Path(recheck.__file__)
PAPER = linear_network_model(paper_graph(3, 10.0, 0.5)).delay_system()
Q0 = [[0, 0], [0, 0], [Fraction(33, 10), Fraction(-33, 10)], [Fraction(-33, 10), Fraction(-33, 10)], [0, 2]]


@pytest.fixture(scope="module")
def enclosure():
    return enclose_linear(PAPER, Q0, 2, radius=Fraction(1, 100), step=Fraction(1, 20))


@pytest.fixture(scope="module")
def document(enclosure):
    return linear_document(enclosure, "Fig. 4, N = 3, K = 10, T = 1/2, a 1 cm box", {"robots": 3})


def _refusal(doc) -> str:
    with pytest.raises(recheck.Rejected) as exc:
        recheck.check(doc)
    message = str(exc.value)
    assert "\n" not in message
    return message


def test_the_true_certificate_is_accepted_in_process_and_its_statement_is_derived(enclosure, document):
    statement = recheck.check(document)
    assert statement.startswith("proved: every solution of the system [sha256:")  # named by its data, not a label
    assert f"at t = {enclosure.final_time}," in statement
    assert f"({enclosure.n_steps} steps of 1/20 re-proved)" in statement
    width = float(statement.split("largest width ")[1].split()[0])
    assert width == pytest.approx(enclosure.width()[-1], rel=1e-2)


def test_the_standalone_file_rechecks_a_gzip_certificate_outside_the_package(tmp_path, document):
    path, checked = write_certificate(document, tmp_path / "cert.json.gz")  # re-checked before it is written
    assert read_certificate(path) == {**document, "statement": checked.statement}
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(RECHECK, alone / "recheck.py")
    out = subprocess.run([sys.executable, "-I", "recheck.py", str(path)], cwd=alone, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("proved:") and out.stdout.count("\n") == 1


def test_the_same_run_gives_the_same_bytes(tmp_path, document):
    a = write_certificate(document, tmp_path / "a.json.gz")[0].read_bytes()
    b = write_certificate(document, tmp_path / "b.json.gz")[0].read_bytes()
    assert a == b


def test_the_rechecker_imports_nothing_but_the_standard_library_and_flint():
    tree = ast.parse(RECHECK.read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert names <= {"gzip", "hashlib", "json", "os", "sys", "fractions", "flint"}, names


def _forge(doc, change):
    forged = copy.deepcopy(doc)
    change(forged)
    return forged


def _halve(text: str, times: int = 1) -> str:
    man, exp = text.split("p")
    return f"{man}p{int(exp) - times}"


def test_a_broken_remainder_bound_is_refused_naming_the_premise(document):
    """The bound R of step 23 (f.x) divided by 2^10: smaller than what the radius polynomial's defect needs."""
    j, i = 23, 2
    assert document["steps"][j]["constant"][i] != "0", "the bound must be positive for lowering it to matter"
    msg = _refusal(_forge(document, lambda d: d["steps"][j]["constant"].__setitem__(
        i, _halve(d["steps"][j]["constant"][i], 10))))
    assert msg.startswith(f"step {j}: premise P3 (remainder bound): R[{i}]"), msg


@pytest.mark.parametrize("case,change,match", [
    ("forcing", lambda d: d["steps"][5]["forcing"].__setitem__(4, _halve(d["steps"][5]["forcing"][4], 10)),
     r"step 5: premise P2 \(forcing\)"),
    ("end", lambda d: d["steps"][7]["end_rad"].__setitem__(4, _halve(d["steps"][7]["end_rad"][4])),
     r"step 7: premise P4 \(end\)"),
    ("start", lambda d: d["steps"][3]["b"][1].__setitem__(0, _halve(d["steps"][3]["b"][1][0])),
     r"step 3: premise P1 \(start\)"),
    ("gain", lambda d: d["system"]["A0"][1].__setitem__(1, "-41"), r"premise P2 \(forcing\)"),
    ("grid", lambda d: d.__setitem__("step", "1/3"), r"premise G \(grid\): the delay 1/2 is not a whole multiple"),
    ("final", lambda d: d["final"]["upper"].__setitem__(3, d["final"]["lower"][3]),
     "final: the claimed box of component 3 does not contain the proved"),
    ("float", lambda d: d["steps"][2]["p"][0].__setitem__(3, 0.5), r"expected an exact number as text"),
    ("short", lambda d: d.__setitem__("steps", d["steps"][:-1]), "short of the horizon"),
    ("swapped", lambda d: d["steps"].__setitem__(slice(10, 12), d["steps"][11:9:-1]), "premise P1 \\(start\\)"),
    ("history", lambda d: d["history"]["radius"].__setitem__(0, "-1/100"), "history.radius\\[0\\] is negative"),
    ("shape", lambda d: d["steps"][0]["b"][0].pop(), r"step 0.b\[0\]: expected \d+ coefficients"),
], ids=lambda v: v if isinstance(v, str) and v.isidentifier() else "")
def test_forged_files_are_refused_naming_what_fails(document, case, change, match):
    import re
    msg = _refusal(_forge(document, change))
    assert re.search(match, msg), msg


@pytest.mark.parametrize("change,match", [
    (lambda d: d.__setitem__("format", "teleop-analysis/abscissa"), "not a teleop-analysis/linear-enclosure"),
    (lambda d: d.__setitem__("order", 61), "order must be a whole number in"),
    (lambda d: d.__setitem__("coordinates", 150), "components \\(limit 200\\)"),
], ids=["format", "order-limit", "size-limit"])
def test_unusable_files_are_refused_before_any_arithmetic(document, change, match):
    import re
    with pytest.raises(recheck.Unusable) as exc:
        recheck.check(_forge(document, change))
    assert re.search(match, str(exc.value)), str(exc.value)


def test_the_command_line_exit_status_says_accepted_rejected_or_unusable(tmp_path, document):
    good = write_certificate(document, tmp_path / "good.json")[0]
    bad = tmp_path / "bad.json"
    forged = copy.deepcopy(document)
    forged["steps"][4]["constant"][1] = "0"
    bad.write_text(json.dumps(forged))
    junk = tmp_path / "junk.json"
    junk.write_bytes(gzip.compress(b"not json"))
    codes = {}
    for name, path in (("good", good), ("bad", bad), ("junk", junk)):
        out = subprocess.run([sys.executable, str(RECHECK), str(path)], capture_output=True, text=True, timeout=120)
        codes[name] = (out.returncode, out.stdout.split(":")[0])
    assert codes == {"good": (0, "proved"), "bad": (1, "rejected"), "junk": (2, "unusable")}, codes


@pytest.mark.parametrize("field", ["description", "parameters", "labels", "notes"])
def test_text_nothing_checks_is_refused(document, field):
    assert "unknown field" in _refusal(_forge(document, lambda d: d.update({field: "the paper's Sec. V network"})))


def test_a_system_label_is_refused(document):
    assert "system must hold exactly A0, A and delays" in _refusal(_forge(document, lambda d: d["system"].update(
        name="Fig. 4")))
