"""The command line: verify (table, JSON, files), errors as one line with exit status 2."""

import json

import pytest

from teleop_analysis.cli import main


def test_verify_json_prints_the_documented_schema_and_a_subset_writes_no_file(tmp_path, capsys):
    assert main(["verify", "--json", "--id", "eq3", "--out", str(tmp_path / "r")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["id"] for c in data["claims"]] == ["eq3"]
    assert set(data["claims"][0]) == {"id", "equation", "statement", "verdict", "conditions", "correct_form",
                                      "evidence", "method", "certificate"}
    # claims.json and claims.md hold the whole ledger: a subset is printed, never written over them
    assert not (tmp_path / "r").exists()


def test_verify_writes_the_whole_ledger(tmp_path, capsys, ledger):
    assert main(["verify", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert json.loads((tmp_path / "claims.json").read_text()) == data and len(data["claims"]) == len(ledger)
    assert "`eq3`" in (tmp_path / "claims.md").read_text()


def test_verify_table_ends_with_the_summary(tmp_path, capsys):
    assert main(["verify", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "eq6-ges" in out and "claims:" in out.strip().splitlines()[-1]


def test_unknown_claim_id_is_one_clear_line_before_any_work(tmp_path, capsys, monkeypatch):
    from teleop_analysis import derivations

    monkeypatch.setattr(derivations, "_claims_of", lambda name: pytest.fail(f"computed {name} for an unknown id"))
    assert main(["verify", "--id", "eq99", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown claim id 'eq99'; known ids:" in err and "Traceback" not in err


def test_verify_id_runs_only_the_module_that_holds_it(monkeypatch, capsys):
    from teleop_analysis import derivations

    ran = []
    real = derivations._claims_of
    monkeypatch.setattr(derivations, "_claims_of", lambda name: ran.append(name) or real(name))
    assert main(["verify", "--id", "eq3", "--id", "eq4"]) == 0
    assert ran == ["teleop_analysis.derivations.kinematics"]


def test_output_path_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["verify", "--out", str(f)]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_unknown_subcommand_exits_with_usage():
    with pytest.raises(SystemExit) as exc:
        main(["frobnicate"])
    assert exc.value.code == 2


@pytest.mark.parametrize("argv,match", [
    (["stability", "--set", "defaults.delay=0.3", "--gain", "3"], r"--gain builds Fig\. 4 and would be ignored"),
    (["stability", "--robots", "0"], r"--robots must be >= 1"),
], ids=["mixed-selection", "no-robots"])
def test_network_selection_refuses_ignored_flags(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert __import__("re").search(match, err) and "Traceback" not in err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("teleop-analysis ")


def test_the_report_gives_its_processes_one_blas_thread_and_keeps_a_value_the_user_set():
    from teleop_analysis.cli.report import BLAS_THREADS, one_blas_thread

    env = {"OPENBLAS_NUM_THREADS": "4", "PATH": "/bin"}
    added = one_blas_thread(env)
    assert set(added) == set(BLAS_THREADS) - {"OPENBLAS_NUM_THREADS"} and set(added.values()) == {"1"}
    assert env["OPENBLAS_NUM_THREADS"] == "4" and all(env[v] == "1" for v in added)
    assert one_blas_thread(env) == {}  # a second call changes nothing
