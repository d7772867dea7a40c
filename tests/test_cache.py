"""The cross-process cache: off unless asked for, equal to the computation, and keyed by the code (never stale)."""

import json
from pathlib import Path

import pytest

from teleop_analysis import cache


def _save(value, path):
    path.write_text(json.dumps(value))


def _load(path):
    return json.loads(path.read_text())


def test_nothing_is_cached_unless_asked(monkeypatch, tmp_path):
    monkeypatch.delenv(cache.ENV, raising=False)
    calls = []
    assert cache.cached("x", lambda: calls.append(1) or 42, _save, _load) == 42
    assert cache.cached("x", lambda: calls.append(1) or 42, _save, _load) == 42
    assert calls == [1, 1] and cache.cache_folder() is None


def test_a_cached_result_is_computed_once_and_read_back(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    calls = []
    first = cache.cached("y", lambda: calls.append(1) or {"a": [0.1, 2.5e-17]}, _save, _load)
    second = cache.cached("y", lambda: calls.append(1) or {"a": [0.0]}, _save, _load)
    assert first == second == {"a": [0.1, 2.5e-17]} and calls == [1]
    (entry,) = tmp_path.glob("y.*.json")
    entry.write_text("{broken")  # an unreadable entry is computed again, not trusted
    assert cache.cached("y", lambda: calls.append(1) or {"b": 1}, _save, _load) == {"b": 1} and calls == [1, 1]


@pytest.mark.parametrize("source", ["claims.py", "scenario/paper_section5.toml"])
def test_the_key_changes_with_any_source_byte(monkeypatch, source):
    cache.code_key.cache_clear()
    before = cache.code_key()
    target = Path(cache.__file__).parent / source
    assert target.is_file()
    real = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: real(self) + (b"#" if self == target else b""))
    cache.code_key.cache_clear()
    try:
        assert cache.code_key() != before, "an edited source must not read results of the old code"
    finally:
        monkeypatch.undo()
        cache.code_key.cache_clear()
    assert cache.code_key() == before


def test_cached_claims_equal_computed_ones(monkeypatch, tmp_path, ledger):
    from teleop_analysis import derivations

    monkeypatch.setenv(cache.ENV, str(tmp_path))
    derivations._claims_of.cache_clear()
    try:
        first = derivations.claims_of(derivations.kinematics)  # computed, then written
        derivations._claims_of.cache_clear()
        again = derivations.claims_of(derivations.kinematics)  # read back from the file
        assert list(tmp_path.glob("claims.kinematics.*.json"))
        assert again == first == {c.id: c for c in ledger if c.id in derivations.kinematics.IDS}
    finally:
        derivations._claims_of.cache_clear()


def _writer(calls, content=b"drawn"):
    def produce(folder):
        calls.append(1)
        paths = [folder / "a.png", folder / "a.pdf"]
        for p in paths:
            p.write_bytes(content + p.suffix.encode())
        return paths
    return produce


def test_cached_files_are_produced_once_and_copied_back_byte_for_byte(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    calls = []
    first = cache.cached_files("figure.a", _writer(calls), _folder(tmp_path / "one"))
    second = cache.cached_files("figure.a", _writer(calls, b"other"), _folder(tmp_path / "two"))
    assert calls == [1], "the second call must read the entry, not produce again"
    assert [p.name for p in second] == ["a.png", "a.pdf"] and all(p.parent == tmp_path / "two" for p in second)
    assert [p.read_bytes() for p in second] == [p.read_bytes() for p in first] == [b"drawn.png", b"drawn.pdf"]


def test_an_incomplete_entry_is_produced_again_and_nothing_is_stored_unless_asked(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    calls = []
    cache.cached_files("figure.a", _writer(calls), _folder(tmp_path / "one"))
    (entry,) = (tmp_path / "cache").glob("figure.a.*")
    (entry / "files.json").unlink()  # as a process killed while storing would leave it
    cache.cached_files("figure.a", _writer(calls), _folder(tmp_path / "two"))
    assert calls == [1, 1] and (entry / "files.json").is_file()
    monkeypatch.delenv(cache.ENV)
    cache.cached_files("figure.a", _writer(calls), _folder(tmp_path / "three"))
    assert calls == [1, 1, 1]


def test_prune_deletes_only_what_other_code_stored(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    key, other = cache.code_key(), "0" * 20
    files = {f"claims.heading.{key}.json": True, "notes.txt": True, f"claims.heading.{other}.json": False,
             f"section5.run.{other}.npz": False}
    folders = {f"figure.a.{key}": True, f"figure.a.{other}": False}
    for name in files:
        (tmp_path / name).write_text("x")
    for name in folders:
        (tmp_path / name).mkdir()
    assert cache.prune() == 3
    assert {name: (tmp_path / name).exists() for name in {**files, **folders}} == {**files, **folders}
    monkeypatch.delenv(cache.ENV)
    assert cache.prune() == 0


def _folder(path):
    path.mkdir(parents=True)
    return path


def test_fingerprints_tell_inputs_apart_by_value_and_agree_on_equal_ones():
    import numpy as np

    a = np.linspace(0.0, 1.0, 5)
    assert cache.fingerprint(a, 3) == cache.fingerprint(a.copy(), 3), "equal inputs, equal names"
    differ = [cache.fingerprint(a, 3), cache.fingerprint(a, 4), cache.fingerprint(a[:4], 3),
              cache.fingerprint(a.astype(np.float32), 3), cache.fingerprint(a.reshape(5, 1), 3),
              cache.fingerprint(np.where(a == 1.0, np.nextafter(1.0, 2.0), a), 3), cache.fingerprint((a, 3))]
    assert len(set(differ)) == len(differ), "values, dtype, shape or one ulp apart must not share an entry"


def test_an_array_and_a_json_value_read_back_equal(monkeypatch, tmp_path):
    import numpy as np

    monkeypatch.setenv(cache.ENV, str(tmp_path))
    calls = []
    value = np.array([[0.1, -2.5e-300], [np.inf, 1 / 3]])
    first = cache.cached_array("arr", lambda: calls.append(1) or value)
    second = cache.cached_array("arr", lambda: calls.append(1) or np.zeros(2))
    assert calls == [1] and second.dtype == value.dtype and np.array_equal(first, value) and \
        np.array_equal(second, value)
    encode, decode = (lambda v: [v[0], list(v[1])]), (lambda v: (v[0], tuple(v[1])))
    got = [cache.cached_json("js", lambda: calls.append(2) or (True, ("a", 0.1 + 0.2)), encode, decode)
           for _ in range(2)]
    assert got == [(True, ("a", 0.30000000000000004))] * 2 and calls == [1, 2]
