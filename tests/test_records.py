"""Damaged or wrong-shaped JSON records: named in one line by the readers, healed by the writers
(a trial by `explore` and so by a sweep, a sweep's record by the sweep), bit-identically."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from macob import explore, load_trial
from macob.atomic import DamagedRecordError
from macob.cli import main
from macob.exploration.store import TrialStore
from macob.sweep import sweep
from macob.sweep_record import read_sweep

ARRAYS = ("motor", "sensory", "module_index", "goals", "interests")
RUN = {"arch": "M-NN-AMB", "seed": 3, "checkpoint_every": 100}
STUDY = """
[study]
name = "records"
trials = 2
iterations = 200
checkpoint_every = 100

[evaluation]
goals = 5
models = ["NN"]

[grid]
architectures = ["RmB", "M-NN-AMB"]
noise = [0.0]
"""


def assert_same(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """An uninterrupted 300-iteration trial (3 chunks of 100)."""
    return explore(iterations=300, out=tmp_path_factory.mktemp("clean") / "t", **RUN)


def _state(clean) -> dict:
    return json.loads((clean.path / "state.json").read_text())


def _config(clean) -> dict:
    return json.loads((clean.path / "config.json").read_text())


# file -> (what it holds, what the message says is wrong)
RECORDS = {
    "state {}": ("state.json", lambda c: {}, "'iterations' is missing"),
    "state a list": ("state.json", lambda c: [1, 2, 3], "must be a JSON object, got [1, 2, 3]"),
    "state iterations a word": (
        "state.json",
        lambda c: {**_state(c), "iterations": "twenty"},
        "'iterations' must be an integer >= 0, got 'twenty'",
    ),
    "state iterations too many": (
        "state.json",
        lambda c: {**_state(c), "iterations": 400},
        "'iterations' is 400 but the chunks end at iteration 300",
    ),
    "state ../x chunk": (
        "state.json",
        lambda c: {**_state(c), "chunks": ["../x"]},
        "'chunks' holds '../x', not a chunk file name",
    ),
    "state chunk gap": (
        "state.json",
        lambda c: {**_state(c), "chunks": _state(c)["chunks"][1:]},
        "does not continue the chunks before it",
    ),
    "state rng a word": (
        "state.json",
        lambda c: {**_state(c), "rng": "pcg"},
        "'rng' must be a JSON object, got 'pcg'",
    ),
    "state bad sha256": (
        "state.json",
        lambda c: {**_state(c), "checkpoints": {"chunk_00000000_00000100.npz": {"sha256": "beef"}}},
        "'sha256' must be 64 hex digits",
    ),
    "state truncated": ("state.json", lambda c: json.dumps(_state(c))[:9], "not valid JSON"),
    "state binary": ("state.json", lambda c: bytes(range(256)), "not valid JSON (byte 128"),
    "config a list": ("config.json", lambda c: [1, 2, 3], "must be a JSON object, got [1, 2, 3]"),
    "config {}": ("config.json", lambda c: {}, "'arch' is missing"),
    "config seed a float": (
        "config.json",
        lambda c: {**_config(c), "seed": 2.5},
        "'seed' must be an integer >= 0, got 2.5",
    ),
    "config env a string": (
        "config.json",
        lambda c: {**_config(c), "env": "reference"},
        "'env' must be a JSON object",
    ),
    "config noise NaN": (
        "config.json",
        lambda c: {**_config(c), "env": {**_config(c)["env"], "noise": "NaN"}},
        "env 'noise' must be a number >= 0",
    ),
    "config truncated": ("config.json", lambda c: json.dumps(_config(c))[:9], "not valid JSON"),
    "config binary": ("config.json", lambda c: b"\xff\xfe\x00garbage", "not valid JSON"),
}


# A damaged state whose checkpoints still vouch for chunks is rebuilt from them (the rest: 0).
SALVAGED = {
    "state iterations a word": 300,
    "state iterations too many": 300,
    "state ../x chunk": 300,
    "state chunk gap": 300,
    "state rng a word": 300,
}


def _damage(out: Path, case: str, clean) -> Path:
    file, content, _ = RECORDS[case]
    value = content(clean)
    payload = (
        value
        if isinstance(value, bytes)
        else (value if isinstance(value, str) else json.dumps(value)).encode()
    )
    (out / file).write_bytes(payload)
    return out / file


@pytest.mark.parametrize("case", list(RECORDS))
def test_a_wrong_record_is_named_by_readers_and_healed_by_explore(tmp_path, clean, case, capsys):
    out = tmp_path / "t"
    shutil.copytree(clean.path, out)
    path = _damage(out, case, clean)
    expected = RECORDS[case][2]
    with pytest.raises(DamagedRecordError) as error:
        load_trial(out)
    message = str(error.value)
    assert message.startswith(f"{path} is damaged: ") and expected in message, message
    assert "\n" not in message

    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["evaluate", str(out), "--goals", "5", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [f"macob: error: {message}"]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # a reader changes nothing

    healed = explore(iterations=300, out=out, **RUN)
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and said[0].startswith(f"macob: {path} is damaged: "), said
    start = SALVAGED.get(case, 0)
    assert said[0].endswith(f"recomputing the trial from iteration {start}"), said
    assert ("rebuilt from the checkpoints it lists" in said[0]) == bool(start), said
    assert_same(healed, clean)
    assert_same(load_trial(out), clean)
    assert _state(healed) == _state(clean) and _config(healed) == _config(clean)


def test_a_wrong_state_resumes_from_its_last_intact_checkpoint(tmp_path, clean, capsys):
    """A state that parses but is wrong ("twenty" iterations), beside a damaged third chunk:
    the first two chunks are vouched for by their checksums, the third is recomputed."""
    out = tmp_path / "t"
    shutil.copytree(clean.path, out)
    (out / "state.json").write_text(json.dumps({**_state(clean), "iterations": "twenty"}))
    third = out / "chunk_00000200_00000300.npz"
    third.write_bytes(third.read_bytes()[:100])
    healed = explore(iterations=300, out=out, **RUN)
    err = capsys.readouterr().err
    assert "rebuilt from the checkpoints it lists; recomputing the trial from iteration 200" in err
    assert_same(healed, clean)
    assert _state(healed) == _state(clean)


def test_a_missing_config_beside_a_state_is_healed(tmp_path, clean, capsys):
    out = tmp_path / "t"
    shutil.copytree(clean.path, out)
    (out / "config.json").unlink()
    assert_same(explore(iterations=300, out=out, **RUN), clean)
    err = capsys.readouterr().err
    assert f"{out / 'config.json'} is damaged: missing beside a state.json; rewritten" in err


def _hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> tuple[Path, Path]:
    """A finished study (2 conditions x 2 trials x 200 iterations) and its conditions file."""
    root = tmp_path_factory.mktemp("records")
    (root / "records.toml").write_text(STUDY)
    sweep(root / "records.toml", root / "clean", workers=1, progress=False)
    return root / "records.toml", root / "clean"


def test_a_damaged_study_heals_each_trial_and_the_rest_goes_on(swept, tmp_path, capsys):
    conditions, clean = swept
    out = tmp_path / "sw"
    shutil.copytree(clean, out)
    _, specs = read_sweep(clean)
    labels = [s.label for s in specs]
    truncated_state = out / labels[0] / "state.json"
    truncated_state.write_bytes(truncated_state.read_bytes()[:9])
    wrong_config = out / labels[1] / "config.json"
    wrong_config.write_text("[1, 2, 3]")
    (out / labels[2] / "config.json").unlink()
    record = out / labels[3] / "sweep.json"
    record.write_text('{"runs": 7}')
    (out / "sweep.json").write_bytes(b"\x00\x01garbage")
    untouched = {p: _hash(p) for p in (out / labels[3]).glob("chunk_*.npz")}

    assert main(["sweep", str(conditions), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    captured = capsys.readouterr()
    err = captured.err
    assert f"{out / 'sweep.json'} is damaged: not valid JSON" in err
    assert "rewritten from the conditions file (its history of runs is lost)" in err
    assert f"{truncated_state} is damaged: not valid JSON" in err
    assert f"{wrong_config} is damaged: the trial configuration must be a JSON object" in err
    assert f"{out / labels[2] / 'config.json'} is damaged: missing beside a state.json" in err
    assert f"{record} is damaged: 'runs' must be a list of JSON objects; started again" in err
    assert "Traceback" not in err
    assert "4 of 4 trials finished" in captured.out and "4 run now" in captured.out
    for spec in specs:
        assert_same(load_trial(out / spec.path), load_trial(clean / spec.path))
        TrialStore(out / spec.path).verify()
    for label in labels[:3]:  # recomputed from iteration 0, and recorded so
        runs = json.loads((out / label / "sweep.json").read_text())["runs"]
        assert len(runs) == 2 and runs[1]["from_iteration"] == 0, runs
        assert runs[1]["explore_seconds"] > 0, runs
    assert json.loads(record.read_text())["runs"] == []
    assert {p: _hash(p) for p in (out / labels[3]).glob("chunk_*.npz")} == untouched
    assert read_sweep(out)[1] == specs
    assert main(["report", str(out), "--no-video"]) == 0


@pytest.mark.parametrize(
    "content, expected",
    [
        (b"\x00garbage", "not valid JSON"),
        (b"[]", "expected a JSON object, got list"),
        (
            b'{"study": "records", "evaluation": {}, "conditions": [{"arch": "XX"}]}',
            "[[condition]] #1 arch: unknown value 'XX'",
        ),
        (
            b'{"study": "records", "evaluation": {}, "conditions": 5}',
            "'conditions' must be a non-empty list",
        ),
    ],
)
def test_a_report_names_a_damaged_sweep_record(swept, tmp_path, capsys, content, expected):
    _, clean = swept
    out = tmp_path / "sw"
    shutil.copytree(clean, out)
    (out / "sweep.json").write_bytes(content)
    assert main(["report", str(out), "--no-video"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"macob: error: {out / 'sweep.json'} is damaged: ") and expected in err
