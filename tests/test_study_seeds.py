"""The seeds of the studies: a study that claims to be independent evidence uses trial seeds that
no other committed study uses; the committed trials.csv lists the seeds its TOML file gives."""

import csv
from pathlib import Path

import pytest

from macob.conditions import load_study

ROOT = Path(__file__).parents[1]
EXPERIMENTS = ROOT / "experiments"
RESULTS = ROOT / "docs" / "results"
# committed result directory -> its conditions file
COMMITTED = {
    "iros2016-tenth": "iros2016-tenth.toml",
    "mujoco100k": "mujoco-100k.toml",
    "table1-controls": "table1-controls.toml",
    "tool3d": "tool3d.toml",
    "contact": "contact.toml",
    "mujoco-tenth": "mujoco-tenth.toml",
    "causes/amb-paper": "causes-amb-paper.toml",
    "causes/lwlr-amb-gram": "causes-lwlr-amb-gram.toml",
    "causes/lwlr-amb-pinv": "causes-lwlr-amb-pinv.toml",
    "causes/lwlr-rgb-gram": "causes-lwlr-rgb-gram.toml",
    "causes/lwlr-rgb-pinv": "causes-lwlr-rgb-pinv.toml",
}
# the committed studies before issue 27's long runs
EARLIER = [
    "iros2016-tenth.toml",
    "mujoco-100k.toml",
    "table1-controls.toml",
    "tool3d.toml",
    "contact.toml",
]
# a study meant as independent evidence -> the studies whose seeds it must not share
INDEPENDENT = {
    "mujoco-tenth.toml": EARLIER,
    "table1-controls.toml": ["iros2016-tenth.toml", "mujoco-100k.toml"],
    "tool3d-100k.toml": [
        *EARLIER,
        "mujoco-tenth.toml",
        "contact-100k.toml",
        "contact-100k-rules.toml",
    ],
    "contact-100k.toml": [*EARLIER, "mujoco-tenth.toml"],
    # contact-100k's rule-based twin shares its seeds (tests/test_envs_contact.py), no other's
    "contact-100k-rules.toml": [*EARLIER, "mujoco-tenth.toml", "tool3d-100k.toml"],
    "causes-lwlr-rgb-gram.toml": [
        *EARLIER,
        "mujoco-tenth.toml",
        "tool3d-100k.toml",
        "contact-100k.toml",
        "causes-amb-paper.toml",
    ],
}


def seeds(toml: str) -> set[int]:
    return {spec.seed for spec in load_study(EXPERIMENTS / toml).trials()}


@pytest.mark.parametrize("study, others", sorted(INDEPENDENT.items()))
def test_independent_studies_share_no_seed(study, others):
    mine = seeds(study)
    assert len(mine) == len(load_study(EXPERIMENTS / study).trials())
    for other in others:
        assert not mine & seeds(other), other


def test_each_cause_tests_two_arms_share_their_seeds():
    """A cause test's pairs: the two variants run on the same trial seeds."""
    for first, second in (
        ("causes-amb-code.toml", "causes-amb-paper.toml"),
        ("causes-lwlr-amb-gram.toml", "causes-lwlr-amb-pinv.toml"),
        ("causes-lwlr-rgb-gram.toml", "causes-lwlr-rgb-pinv.toml"),
    ):
        assert seeds(first) == seeds(second)
    assert seeds("causes-lwlr-amb-gram.toml") <= seeds("iros2016-tenth.toml")


def test_mujoco100k_shares_the_kinematic_tenths_seeds():
    """mujoco-100k is labelled as a perturbation of the tenth, not as independent evidence."""
    assert seeds("mujoco-100k.toml") <= seeds("iros2016-tenth.toml")


@pytest.mark.parametrize("directory, toml", sorted(COMMITTED.items()))
def test_committed_trials_list_their_studys_seeds(directory, toml):
    listed = RESULTS / directory / "trials.csv"
    if not listed.is_file():
        pytest.skip(f"{listed} is not committed yet")
    expected = {
        (s.condition.name, s.index): s.seed for s in load_study(EXPERIMENTS / toml).trials()
    }
    with listed.open() as f:
        rows = list(csv.DictReader(f))
    assert rows
    for row in rows:
        assert expected[(row["condition"], int(row["index"]))] == int(row["seed"])
