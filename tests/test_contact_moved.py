"""experiments/contact_moved.py: who moved what per trial and per architecture, and the paired
comparison of two worlds run on the same seeds (the trial pair as the unit), against brute force.
"""

import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracles import brute_paired_two_sided

from macob import explore, load_trial, make_env
from macob.envs.probe import moved, tool_items

ROOT = Path(__file__).parents[1]
SCRIPT = ROOT / "experiments" / "contact_moved.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("contact_moved", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_who_moved_what_per_trial_sums_to_the_per_architecture_table(script, tmp_path):
    """Its per-trial rows (for paired tests against the rule-based twin) are each trial's own
    counts, "objects" the movements that changed any object's values, and the
    per-architecture table their sums."""
    for index, seed in enumerate((11, 12)):
        out = tmp_path / "RmB" / "noise-0" / f"trial-{index:03d}"
        explore(arch="RmB", env="mujoco-contact", iterations=300, seed=seed, out=out)
    rows = script.trial_counts(tmp_path)
    assert [(r["condition"], r["index"], r["seed"]) for r in rows] == [
        ("RmB/noise-0", 0, 11),
        ("RmB/noise-0", 1, 12),
    ]
    env = make_env("mujoco-contact", seed=0)
    rest = env.execute(np.zeros(env.motor_dim))
    objects = np.concatenate(
        [np.arange(env.layout.dim)[env.layout.slice(o.name)] for o in env.scene.objects]
    )
    for row, index in zip(rows, (0, 1), strict=True):
        trial = load_trial(tmp_path / "RmB" / "noise-0" / f"trial-{index:03d}")
        hits = moved(env, trial.sensory, tool_items(env))
        assert row["movements"] == 300 and row["stick1"] == int(hits[:, 0].sum())
        changed = [(s[objects] != rest[objects]).any() for s in trial.sensory]
        assert row["objects"] == sum(changed)
        assert row["flung"] <= row["objects"] <= row["movements"]
    assert sum(r["stick1"] + r["stick2"] for r in rows) > 0
    (summed,) = script.counts(tmp_path)
    assert summed["trials"] == 2 and list(summed)[:3] == ["architecture", "trials", "movements"]
    for key in list(rows[0])[4:]:
        assert summed[key] == rows[0][key] + rows[1][key]


def _row(condition, seed, **counts):
    return {
        "condition": condition,
        "index": "0",
        "seed": str(seed),
        "architecture": condition.split("/")[0],
        "movements": 100,
        **counts,
    }


def _study(condition, objects, flung=None):
    flung = [0] * len(objects) if flung is None else flung
    return [
        _row(condition, seed, objects=o, flung=f)
        for seed, (o, f) in enumerate(zip(objects, flung, strict=True))
    ]


def test_paired_rows_are_brute_force_sign_flips_holm_within_a_measure(script):
    contact = _study("RmB/noise-0", [9, 7, 8, 12, 6])
    contact += _study("M-NN-AMB/noise-0", [40, 33, 51, 47, 38], [1, 0, 0, 2, 0])
    rules = _study("RmB/noise-0", [8, 7, 9, 10, 6])
    rules += _study("M-NN-AMB/noise-0", [20, 21, 30, 19, 25])
    rules.append(_row("M-NN-AMB/noise-0", 99, objects=1, flung=0))  # no twin: not paired
    rows = script.paired_rows(contact, rules, labels=("contact", "rules"))
    assert [(r["measure"], r["architecture"]) for r in rows] == [
        ("objects", "RmB"),
        ("objects", "M-NN-AMB"),
        ("flung", "RmB"),
        ("flung", "M-NN-AMB"),
    ]
    amb = rows[1]
    assert amb["pairs"] == 5 and amb["median_contact"] == 40 and amb["median_rules"] == 21
    assert amb["median_difference"] == np.median([20, 12, 21, 28, 13])
    assert amb["p_two_sided"] == pytest.approx(
        brute_paired_two_sided([40, 33, 51, 47, 38], [20, 21, 30, 19, 25])
    )
    assert amb["p_two_sided"] == pytest.approx(2 / 32) and amb["p_floor"] == pytest.approx(2 / 32)
    rmb = rows[0]
    assert rmb["p_two_sided"] == pytest.approx(
        brute_paired_two_sided([9, 7, 8, 12, 6], [8, 7, 9, 10, 6])
    )
    for family in (rows[:2], rows[2:]):
        p = sorted(r["p_two_sided"] for r in family)
        holm = [min(1.0, 2 * p[0]), min(1.0, max(2 * p[0], p[1]))]
        assert sorted(r["p_holm"] for r in family) == pytest.approx(holm)
    assert rows[2]["p_two_sided"] == 1.0  # all differences zero
    assert amb["verdict"] == "no difference shown"  # 2 / 32 doubled by Holm: 0.125


def _write(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def test_the_paired_command_writes_the_table_and_refuses_bad_input(tmp_path):
    a = [_row("RmB/noise-0", s, objects=10 + s, flung=0) for s in range(6)]
    b = [_row("RmB/noise-0", s, objects=s, flung=0) for s in range(6)]
    _write(tmp_path / "a.csv", a)
    _write(tmp_path / "b.csv", b)
    run = [sys.executable, str(SCRIPT)]
    done = subprocess.run(
        run + ["--paired", "a.csv", "b.csv", "--labels", "contact", "rules", "--out", "p.csv"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT)},
    )
    assert done.returncode == 0, done.stderr
    (objects, flung) = list(csv.DictReader(open(tmp_path / "p.csv")))
    assert objects["measure"] == "objects" and float(objects["p_two_sided"]) == pytest.approx(
        2 / 64
    )
    assert objects["verdict"] == "contact more" and float(objects["median_difference"]) == 10
    assert "| RmB | objects | 6 |" in done.stdout
    written = (tmp_path / "p.csv").read_text()
    for args in ([], ["sweep", "--paired", "a.csv", "b.csv"], ["--paired", "a.csv", "missing.csv"]):
        bad = subprocess.run(
            run + args, cwd=tmp_path, capture_output=True, text=True, env={"PYTHONPATH": str(ROOT)}
        )
        assert bad.returncode == 2 and "Traceback" not in bad.stderr, (args, bad.stderr)
        assert bad.stderr.strip().splitlines()[-1].startswith("contact_moved.py: error:")
    # nothing written: the earlier table is intact, and no default output appeared
    assert (tmp_path / "p.csv").read_text() == written and not (tmp_path / "docs").exists()
