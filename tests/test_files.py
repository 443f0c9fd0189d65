"""Files are whole or absent: atomic saves, and loads that refuse truncated or foreign files by
name (issue 12, "Files")."""

import json

import numpy as np
import pytest

import forcelab
from forcelab import SimResult, files
from forcelab.files import jsonable


@pytest.fixture(scope="module")
def result():
    return forcelab.run("baseline/impedance-wall", {"sim.duration": "0.05"})


def leftovers(folder):
    """Temporary files an atomic write would leave behind if it failed to clean up."""
    return sorted(p.name for p in folder.rglob("*.tmp"))


def test_save_then_load_round_trips_signals_and_meta_exactly(result, tmp_path):
    d = result.save(tmp_path / "run")
    back = SimResult.load(d)
    assert set(back.signals) == set(result.signals)
    for key, arr in result.signals.items():
        assert back[key].dtype == arr.dtype
        np.testing.assert_array_equal(back[key], arr)
    # JSON has no tuples: the meta comes back as its JSON form, otherwise unchanged
    assert back.meta == json.loads(json.dumps(result.meta, default=jsonable))
    assert back.meta["config"]["environment"]["stiffness"] == 5000.0
    assert sorted(p.name for p in d.iterdir()) == ["meta.json", "result.csv", "result.mat",
                                                   "result.npz"]


def test_a_truncated_result_is_refused_naming_the_file(result, tmp_path):
    d = result.save(tmp_path / "run")
    data = (d / "result.npz").read_bytes()
    (d / "result.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"result\.npz.*truncated or corrupt"):
        SimResult.load(d)


def test_a_text_file_renamed_npz_is_refused_naming_the_file(tmp_path):
    (tmp_path / "result.npz").write_text("t,q_0\n0.0,1.0\n")
    with pytest.raises(ValueError, match=r"result\.npz.*not an NPZ archive"):
        SimResult.load(tmp_path)


def test_a_pickled_object_array_is_refused(tmp_path):
    np.savez(tmp_path / "result.npz", t=np.arange(3.0), q=np.array([{"a": 1}, None, 2],
                                                                    dtype=object))
    with pytest.raises(ValueError, match=r"result\.npz.*'q'.*pickled"):
        SimResult.load(tmp_path)


def test_an_npz_lacking_forcelab_keys_or_rows_is_refused(tmp_path):
    np.savez(tmp_path / "result.npz", weights=np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"result\.npz.*lacks \['t'\]"):
        SimResult.load(tmp_path)
    np.savez(tmp_path / "result.npz", t=np.arange(3.0), q=np.ones((4, 2)))
    with pytest.raises(ValueError, match=r"result\.npz.*\['q'\].*one row"):
        SimResult.load(tmp_path)
    np.savez(tmp_path / "result.npz", t=np.arange(3.0))
    (tmp_path / "meta.json").write_text('{"scenario": "bas')
    with pytest.raises(ValueError, match=r"meta\.json.*not valid JSON"):
        SimResult.load(tmp_path)


def _fail_mid_write(fh, **_):
    fh.write(b"PK\x03\x04 half an archive")
    raise OSError("disk full")


def test_a_failed_save_leaves_no_file_and_no_temp_file(result, tmp_path, monkeypatch):
    monkeypatch.setattr(np, "savez_compressed", _fail_mid_write)
    with pytest.raises(OSError, match="disk full"):
        result.save(tmp_path / "run")
    assert list((tmp_path / "run").iterdir()) == []        # no result.npz, no side files
    assert leftovers(tmp_path) == []


def test_a_failed_overwrite_keeps_the_good_file(result, tmp_path, monkeypatch):
    d = result.save(tmp_path / "run")
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    monkeypatch.setattr(np, "savez_compressed", _fail_mid_write)
    with pytest.raises(OSError, match="disk full"):
        result.truncated(10).save(d)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before    # all four untouched
    assert leftovers(tmp_path) == []
    assert len(SimResult.load(d)) == len(result)


def test_atomic_write_text_and_a_failing_writer(tmp_path):
    target = tmp_path / "note.txt"
    files.atomic_write_text(target, "first\n")

    def boom(fh):
        fh.write("sec")
        raise KeyboardInterrupt  # an interrupt mid-write is cleaned up too

    with pytest.raises(KeyboardInterrupt):
        files.atomic_write(target, boom, binary=False)
    assert target.read_text() == "first\n" and leftovers(tmp_path) == []
    files.atomic_save_npz(tmp_path / "plain", {"a": np.arange(2)})
    assert (tmp_path / "plain").is_file()          # no ".npz" appended behind our back
    np.testing.assert_array_equal(files.load_npz(tmp_path / "plain")["a"], [0, 1])


def test_sweep_point_files_are_written_whole(tmp_path):
    grid = {"environment.stiffness": [2000.0, 8000.0], "sim.duration": [0.02]}
    points = forcelab.sweep("baseline/parallel-force-wall", grid, out=tmp_path / "sw")
    names = sorted(p.name for p in (tmp_path / "sw").iterdir())
    assert names == ["point-00000.json", "point-00001.json"]
    for k, p in enumerate(points):
        saved = json.loads((tmp_path / "sw" / names[k]).read_text())
        assert saved["index"] == k and saved["scenario"] == "baseline/parallel-force-wall"
        assert saved["overrides"] == p.overrides and saved["metrics"] == p.metrics
