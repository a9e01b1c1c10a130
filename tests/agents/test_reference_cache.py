"""The reference cache: computed once, kept on disk, bound to the code and the CPU."""

from __future__ import annotations

import multiprocessing
import pickle
import re

import pytest

from milligym import _provenance
from milligym.agents import reference_cache
from milligym.agents.reference_cache import ReferenceCache, options_key


def test_a_reference_is_computed_once_and_read_back_by_a_new_cache(tmp_path):
    path = tmp_path / "refs.pkl"
    calls = []

    def compute():
        calls.append(1)
        return {"returns": [1.0, 2.0]}

    cache = ReferenceCache(path)
    assert cache.get(("oracle", "k"), compute) == {"returns": [1.0, 2.0]}
    assert cache.get(("oracle", "k"), compute) == {"returns": [1.0, 2.0]}
    assert len(calls) == 1 and path.is_file()  # written at once, not at the end
    again = ReferenceCache(path)
    assert ("oracle", "k") in again
    assert again.get(("oracle", "k"), compute) == {"returns": [1.0, 2.0]} and len(calls) == 1
    assert ("oracle", "other") not in again


def test_an_in_memory_cache_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cache = ReferenceCache(None)
    assert cache.get("k", lambda: 3) == 3
    cache.save()
    assert list(tmp_path.iterdir()) == []


def test_two_caches_sharing_a_file_keep_each_others_entries(tmp_path):
    # two benchmarks opened the same file before either wrote: the second write merges
    # the first's entry instead of replacing the file with its own
    path = tmp_path / "refs.pkl"
    first, second = ReferenceCache(path), ReferenceCache(path)
    first.get("a", lambda: 1)
    second.get("b", lambda: 2)
    assert ReferenceCache(path).entries == {"a": 1, "b": 2}


def test_a_key_another_process_wrote_meanwhile_is_read_not_computed(tmp_path):
    path = tmp_path / "refs.pkl"
    first, second = ReferenceCache(path), ReferenceCache(path)
    first.get("a", lambda: 1)

    def must_not_run():
        raise AssertionError("recomputed a reference the file already holds")

    assert second.get("a", must_not_run) == 1


def _write_keys(path, prefix, n):
    cache = ReferenceCache(path)
    for k in range(n):
        cache.get(f"{prefix}{k}", lambda k=k: k)


def test_processes_writing_one_file_at_once_lose_no_entry(tmp_path):
    path = tmp_path / "refs.pkl"
    context = multiprocessing.get_context("fork")
    workers = [context.Process(target=_write_keys, args=(path, p, 25)) for p in "xyz"]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join(60)
        assert worker.exitcode == 0
    entries = ReferenceCache(path).entries
    assert sorted(entries) == sorted(f"{p}{k}" for p in "xyz" for k in range(25))


def test_a_file_replaced_by_a_foreign_cache_is_not_overwritten_by_a_save(tmp_path):
    path = tmp_path / "refs.pkl"
    cache = ReferenceCache(path)
    cache.get("a", lambda: 1)
    foreign = {**reference_cache.current_provenance(), "cpu": "elsewhere"}
    path.write_bytes(pickle.dumps({"provenance": foreign, "entries": {"k": 1}}))
    before = path.read_bytes()
    with pytest.raises(ValueError, match="cpu 'elsewhere'"):
        cache.get("b", lambda: 2)
    assert path.read_bytes() == before


@pytest.mark.parametrize("field", ["milligym_files", "cpu", "format"])
def test_a_cache_of_other_code_or_another_machine_is_refused_and_kept(tmp_path, field):
    path = tmp_path / "refs.pkl"
    provenance = {**reference_cache.current_provenance(), field: "elsewhere"}
    path.write_bytes(pickle.dumps({"provenance": provenance, "entries": {"k": 1}}))
    before = path.read_bytes()
    with pytest.raises(ValueError, match=rf"{re.escape(str(path))}.*{field} 'elsewhere'"):
        ReferenceCache(path)
    assert path.read_bytes() == before  # nothing the user saved is lost


@pytest.mark.parametrize("content", [b"not a pickle", pickle.dumps([1, 2])])
def test_a_file_that_is_no_cache_is_refused_and_kept(tmp_path, content):
    path = tmp_path / "refs.pkl"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=r"not a reference cache"):
        ReferenceCache(path)
    assert path.read_bytes() == content


def test_the_fingerprints_follow_the_files_and_name_the_cpu(tmp_path, monkeypatch):
    code = _provenance.source_fingerprint()
    both = _provenance.source_fingerprint(_provenance.CODE_AND_DATA_SUFFIXES)
    assert re.fullmatch(r"[0-9a-f]{12}", code) and re.fullmatch(r"[0-9a-f]{12}", both)
    assert code != both  # the data files (tuned baselines, presets) count for references
    assert re.fullmatch(r"[\w-]+/[0-9a-f]{12}", _provenance.machine_fingerprint())
    # a copy of the package with one byte changed has another fingerprint
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(_provenance, "__file__", str(package / "_provenance.py"))
    first = _provenance.source_fingerprint()
    (package / "a.py").write_text("x = 2\n")
    assert _provenance.source_fingerprint() != first


def test_the_options_key_is_independent_of_the_order_of_the_options():
    assert options_key({"robot": "biped", "randomize": True}) == options_key(
        {"randomize": True, "robot": "biped"}
    )
    assert options_key({"randomize": True}) != options_key({"randomize": False})


def test_the_suite_refuses_a_bad_cache_before_playing_anything(tmp_path, capsys):
    from milligym.agents import scores

    path = tmp_path / "refs.pkl"
    path.write_bytes(b"not a pickle")
    with pytest.raises(SystemExit) as stop:
        scores.main(["--suite", "standard", "--episodes", "1", "--cache", str(path)])
    assert stop.value.code == 2
    assert "--cache" in capsys.readouterr().err and path.read_bytes() == b"not a pickle"
