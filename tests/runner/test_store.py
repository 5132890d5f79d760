"""bindings/runner/store.py: a chunk file is trusted only if its bytes hash, with its key, to the
hash in its name; a damaged file or two files swapped are rejected and computed again, also when
the manifest never listed them (a client killed between two manifest writes)."""
from __future__ import annotations

import json

import pytest

pa = pytest.importorskip("pyarrow")

from bindings.runner import store as S  # noqa: E402

INPUTS = {"n": 3}


def _store(folder):
    keys = [S.chunk_key("t", S.study_key("t", INPUTS, "v"), i, {"span": [i, i + 1]}) for i in range(3)]
    return S.Store(folder, "test kind", "t", INPUTS, [(k, {"i": i}) for i, k in enumerate(keys)], version="v")


def _table(i):
    return pa.table({"x": [float(i), float(i) + 0.5], "i": [i, i]})


def _filled(folder, manifest=True):
    st = _store(folder)
    st.open()
    for i, (k, _) in enumerate(st.chunks):
        st.add(k, _table(i))
    if manifest:
        st.write_manifest()
    else:  # as after a SIGKILL before the next manifest write: the chunks are on disk, not listed
        st.done.clear()
        st.write_manifest()
    return st


def _files(folder):
    return sorted((folder / S.CHUNKS).glob("*.parquet"))


@pytest.mark.parametrize("manifest", [True, False], ids=["listed", "unlisted"])
def test_a_byte_flip_that_still_parses_is_computed_again(tmp_path, manifest):
    _filled(tmp_path / "s", manifest)
    f = _files(tmp_path / "s")[1]
    t = S.read_table(f)
    bad = S.table_bytes(pa.table({"x": [1.0, 9.5], "i": [1, 1]}))  # a valid Parquet file, other numbers
    f.write_bytes(bad)
    assert S.read_table(f).num_rows == t.num_rows  # it still parses
    st = _store(tmp_path / "s")
    assert st.open(resume=True) == 2
    assert [k for k, _ in st.missing()] == [st.chunks[1][0]] and st.rejected == [str(f)]
    assert not f.exists()  # removed: its chunk is computed again


@pytest.mark.parametrize("manifest", [True, False], ids=["listed", "unlisted"])
def test_two_chunk_files_swapped_are_both_computed_again(tmp_path, manifest):
    _filled(tmp_path / "s", manifest)
    a, b = _files(tmp_path / "s")[:2]
    da, db = a.read_bytes(), b.read_bytes()
    a.write_bytes(db)
    b.write_bytes(da)
    st = _store(tmp_path / "s")
    assert st.open(resume=True) == 1
    assert sorted(k for k, _ in st.missing()) == sorted(k for k, _ in st.chunks[:2])
    assert sorted(st.rejected) == sorted([str(a), str(b)])


def test_a_file_renamed_to_another_chunks_name_is_rejected(tmp_path):
    _filled(tmp_path / "s")
    a, b = _files(tmp_path / "s")[:2]
    key_b = b.name.split(".")[0]
    moved = a.with_name(f"{key_b}.{a.name.split('.')[1]}.parquet")  # b's key, a's bytes and hash
    b.unlink()
    a.rename(moved)
    st = _store(tmp_path / "s")
    st.open()
    assert st.resumed == 1 and str(moved) in st.rejected


def test_the_intact_chunks_are_kept_and_the_names_say_their_hash(tmp_path):
    st0 = _filled(tmp_path / "s")
    man = json.loads((tmp_path / "s" / S.MANIFEST).read_text())
    for k, _ in st0.chunks:
        data = (tmp_path / "s" / man["chunks"][k]["file"]).read_bytes()
        assert man["chunks"][k]["file"] == f"{S.CHUNKS}/{S.chunk_name(k, data)}"
    st = _store(tmp_path / "s")
    assert st.open(resume=True) == 3 and not st.rejected and not st.missing()


def test_a_seed_store_is_reused_by_links_and_left_as_it_is(tmp_path):
    _filled(tmp_path / "final")
    f = _files(tmp_path / "final")[0]
    f.write_bytes(f.read_bytes()[:-3] + b"xyz")  # damaged in the previous output: not taken, not touched
    before = {p.name: p.read_bytes() for p in _files(tmp_path / "final")}
    st = _store(tmp_path / "partial")
    assert st.open(seed=tmp_path / "final") == 2 and st.rejected == [str(f)]
    assert {p.name: p.read_bytes() for p in _files(tmp_path / "final")} == before
    linked = _files(tmp_path / "partial")
    assert len(linked) == 2 and all(p.stat().st_nlink == 2 for p in linked)
