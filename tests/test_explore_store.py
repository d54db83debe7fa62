"""The trial store in one process: compressed chunks, checksums, healing, extension, modes."""

import errno
import json
import os
import shutil
import stat

import numpy as np
import pytest

from macob import atomic, explore, load_trial
from macob.exploration.state import TrialState
from macob.exploration.store import DamagedTrialError, StoreWriteError, TrialStore
from macob.exploration.trial import TrialConfigError

ARRAYS = ("motor", "sensory", "module_index", "goals", "interests")
RUN = {"arch": "M-NN-AMB", "seed": 3, "checkpoint_every": 100}


def assert_same(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """An uninterrupted 300-iteration trial (3 chunks of 100)."""
    return explore(iterations=300, out=tmp_path_factory.mktemp("clean") / "t", **RUN)


def copy_of(trial, tmp_path):
    out = tmp_path / "t"
    shutil.copytree(trial.path, out)
    return out


def test_chunks_are_compressed_and_lossless(tmp_path):
    rng = np.random.default_rng(0)
    arrays = {
        "motor": rng.uniform(-1, 1, (50, 12)),
        "sensory": rng.normal(size=(50, 93)),
        "module": rng.integers(0, 15, 50).astype(np.int16),
        "goal": np.where(rng.random((50, 93)) < 0.9, np.nan, rng.normal(size=(50, 93))),
        "interest": rng.random((50, 15)) * 1e-300,
    }
    store = TrialStore(tmp_path)
    rng_states = {"explorer": rng.bit_generator.state, "env": rng.bit_generator.state}
    state = store.write_chunk(arrays, TrialState(), rng_states)
    name = state.chunks[0]
    with np.load(tmp_path / name) as chunk:
        assert chunk.zip.infolist()[0].compress_type != 0  # deflated members
    loaded = store.load()
    for key, value in arrays.items():
        assert loaded[key].dtype == value.dtype
        np.testing.assert_array_equal(loaded[key], value)  # NaN positions included
    assert state.checkpoints[name]["rng"] == rng_states == state.rng_after(name) == state.rng
    assert len(state.sha256(name) or "") == 64 and state.iterations == 50
    assert TrialState.from_json(json.loads((tmp_path / "state.json").read_text())) == state


def test_load_is_the_concatenation_of_the_chunks(clean):
    store = TrialStore(clean.path)
    state = store.state()
    assert len(state.chunks) == 3
    loaded = store.load()
    for key in loaded:
        parts = []
        for name in state.chunks:
            with np.load(clean.path / name) as chunk:
                parts.append(chunk[key])
        expected = np.concatenate(parts)
        assert loaded[key].dtype == expected.dtype
        np.testing.assert_array_equal(loaded[key], expected)


def test_a_chunk_unlike_the_others_is_named(tmp_path):
    """A chunk whose array has another dtype or row shape than the first chunk's is damage, not
    silently cast."""
    rng = np.random.default_rng(1)

    def arrays(n, motor_dtype=np.float64, sensory_dim=93):
        return {
            "motor": rng.uniform(-1, 1, (n, 12)).astype(motor_dtype),
            "sensory": rng.normal(size=(n, sensory_dim)),
            "module": rng.integers(0, 15, n).astype(np.int16),
            "goal": rng.normal(size=(n, sensory_dim)),
            "interest": rng.random((n, 15)),
        }

    for case, second in (
        ("dtype", arrays(5, motor_dtype=np.float32)),
        ("shape", arrays(5, sensory_dim=92)),
    ):
        store = TrialStore(tmp_path / case)
        store.path.mkdir()
        rng_states = {"explorer": rng.bit_generator.state, "env": rng.bit_generator.state}
        state = store.write_chunk(arrays(10), TrialState(), rng_states)
        store.write_chunk(second, state, rng_states)
        with pytest.raises(DamagedTrialError, match="chunk_00000010_00000015.npz is damaged"):
            store.load()


def test_old_uncompressed_store_without_checksums_is_read(tmp_path, clean):
    """A store of the previous format: np.savez chunks, a state with no "checkpoints"."""
    out = tmp_path / "old"
    out.mkdir()
    shutil.copy(clean.path / "config.json", out)
    state = json.loads((clean.path / "state.json").read_text())
    for name in state["chunks"]:
        with np.load(clean.path / name) as chunk:
            np.savez(out / name, **{k: chunk[k] for k in chunk.files})
    del state["checkpoints"]
    (out / "state.json").write_text(json.dumps(state))
    assert_same(load_trial(out), clean)
    TrialStore(out).verify()
    # damage in an old store is caught by the zip CRC and healed from iteration 0
    path = out / state["chunks"][1]
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(DamagedTrialError, match="chunk_00000100_00000200.npz is damaged"):
        load_trial(out)
    assert_same(explore(iterations=300, out=out, **RUN), clean)


@pytest.mark.parametrize("damage", ["truncate", "flip", "delete"])
def test_damaged_chunk_is_named_and_healed(tmp_path, clean, capsys, damage):
    out = copy_of(clean, tmp_path)
    path = out / "chunk_00000100_00000200.npz"
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        flipped = bytearray(data)
        flipped[len(data) // 2] ^= 0x01
        path.write_bytes(bytes(flipped))
    else:
        path.unlink()
    with pytest.raises(DamagedTrialError) as error:
        load_trial(out)
    message = str(error.value)
    assert "\n" not in message and str(path) in message
    assert "last intact checkpoint is at iteration 100" in message
    with pytest.raises(DamagedTrialError):
        TrialStore(out).verify()
    healed = explore(iterations=300, out=out, **RUN)
    assert "damaged" in capsys.readouterr().err
    assert_same(healed, clean)
    assert_same(load_trial(out), clean)
    TrialStore(out).verify()


def test_strays_are_removed_on_resume(tmp_path, clean):
    out = copy_of(clean, tmp_path)
    state = json.loads((out / "state.json").read_text())
    (out / "chunk_00000300_00000400.npz").write_bytes(b"half")
    (out / ".state.json.abc.tmp").write_bytes(b"{")
    assert_same(explore(iterations=300, out=out, **RUN), clean)
    assert sorted(p.name for p in out.glob("chunk_*")) == state["chunks"]
    assert not list(out.glob(".*.tmp"))


def test_extension_is_bit_identical_and_fewer_iterations_refused(tmp_path, clean):
    longer = explore(iterations=450, out=tmp_path / "long", **RUN)
    out = copy_of(clean, tmp_path)
    extended = explore(iterations=450, out=out, **RUN)
    assert_same(extended, longer)
    assert json.loads((out / "config.json").read_text())["iterations"] == 450
    assert load_trial(out).finished
    with pytest.raises(TrialConfigError, match="holds 450 iterations, more than the 300 asked"):
        explore(iterations=300, out=out, **RUN)
    assert_same(load_trial(out), longer)


def test_full_disk_is_one_line_and_loses_nothing(tmp_path, clean, monkeypatch):
    """ENOSPC injected at the fsync of the third chunk's temporary file."""
    real_fsync, calls = os.fsync, {"n": 0}

    def full(fd):
        if os.readlink(f"/proc/self/fd/{fd}").endswith(".tmp"):
            calls["n"] += 1
            if calls["n"] == 6:  # config, chunk 1, state, chunk 2, state, chunk 3
                raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", full)
    out = tmp_path / "t"
    with pytest.raises(StoreWriteError) as error:
        explore(iterations=300, out=out, **RUN)
    message = str(error.value)
    assert "\n" not in message and error.value.__cause__ is None
    assert "chunk_00000200_00000300.npz: the disk is full" in message
    assert "the last checkpoint, at iteration 200, is intact" in message
    assert "free" in message and "run the same command again" in message
    assert not list(out.glob(".*.tmp"))
    monkeypatch.setattr(atomic.os, "fsync", real_fsync)
    assert load_trial(out).iterations == 200
    assert_same(explore(iterations=300, out=out, **RUN), clean)


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_atomic_writes_follow_the_umask(tmp_path, monkeypatch, umask, mode):
    monkeypatch.setattr(atomic, "FILE_MODE", 0o666 & ~umask)
    atomic.write_json(tmp_path / "a.json", {"a": 1})
    atomic.save_npz(tmp_path / "b.npz", x=np.zeros(3))
    atomic.write_text(tmp_path / "c.csv", "x\n")
    for name in ("a.json", "b.npz", "c.csv"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, name


def test_umask_is_read_without_changing_it():
    before = os.umask(0o027)
    try:
        assert atomic._read_umask() == 0o027
        assert os.umask(0o027) == 0o027
    finally:
        os.umask(before)
