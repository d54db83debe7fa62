"""Who discovers the tools first (macob/report/discovery_order.py, experiments/discovery_order.py):
which pairs are tested, exact p-values against brute force with censored trials, Holm, the
reader of discoveries.csv and the script's output and errors."""

import csv
import io
import itertools
import subprocess
import sys
from math import comb
from pathlib import Path

import numpy as np
import pytest

from macob.report.compare import holm
from macob.report.discovery_order import discovery_order, order_csv, read_discoveries
from macob.report.tables import to_csv

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "experiments" / "discovery_order.py"


def _rows(spec):
    """discoveries.csv rows from {(arch, noise): [(stick, object, interest), ...]}."""
    rows = []
    for (arch, noise), trials in spec.items():
        for index, (stick, obj, interest) in enumerate(trials):
            rows.append(
                {
                    "condition": f"{arch}/noise-{noise:g}",
                    "architecture": arch,
                    "noise": noise,
                    "index": index,
                    "seed": 100 + index,
                    "hand": 1,
                    "stick": stick,
                    "object": obj,
                    "interest": interest,
                }
            )
    return rows


STUDY = {
    ("RmB", 0.0): [(30, 200, None), (40, None, None), (10, 150, None)],
    ("M-NN-RMB", 0.0): [(20, 300, 4000), (50, 90, 5000), (5, 600, 3000)],
    ("M-NN-AMB", 0.0): [(90, 1200, 6000), (None, None, 7000), (70, 1500, None)],
    ("M-LWLR-AMB", 0.0): [(15, 400, 9000), (25, 500, 9500), (35, 450, 8000)],
    ("M-NN-AMB", 0.1): [(60, 700, 2000), (80, 900, 2500)],
    ("RmB", 0.1): [(5, 100, None), (8, None, None)],
}


def _brute_p(lower, higher):
    """The share of the C(n1 + n2, n1) labellings whose `lower` rank sum (midranks, never =
    later than every iteration and tied with the other nevers) is at most the observed."""
    pooled = [np.inf if v is None else v for v in (*lower, *higher)]
    ranks = [sum(w < v for w in pooled) + (sum(w == v for w in pooled) + 1) / 2 for v in pooled]
    n1 = len(lower)
    observed = sum(ranks[:n1])
    sums = [
        sum(ranks[i] for i in chosen) for chosen in itertools.combinations(range(len(pooled)), n1)
    ]
    return sum(s <= observed + 1e-9 for s in sums) / len(sums)


def test_each_active_architecture_is_tested_against_each_other_at_its_noise_and_a_pair_once():
    orders = discovery_order(_rows(STUDY))
    tested = [(o.event, o.noise, o.active, o.other) for o in orders]
    others = {
        "stick": ["RmB", "M-NN-RMB", "M-LWLR-AMB"],
        "object": ["RmB", "M-NN-RMB", "M-LWLR-AMB"],
        "interest": ["M-NN-RMB", "M-LWLR-AMB"],  # RmB has no module per space
    }
    expected = []
    for event in ("stick", "object", "interest"):
        expected += [(event, 0.0, "M-NN-AMB", o) for o in others[event]]
        # M-LWLR-AMB against M-NN-AMB was tested above, the other way round
        expected += [(event, 0.0, "M-LWLR-AMB", o) for o in others[event] if o != "M-LWLR-AMB"]
        if event != "interest":
            expected += [(event, 0.1, "M-NN-AMB", "RmB")]
    assert sorted(tested) == sorted(expected) and len(tested) == len(set(tested))


def test_exact_p_values_equal_brute_force_with_never_ranked_last():
    orders = discovery_order(_rows(STUDY))
    column = {"stick": 0, "object": 1, "interest": 2}
    for o in orders:
        a = [t[column[o.event]] for t in STUDY[o.active, o.noise]]
        b = [t[column[o.event]] for t in STUDY[o.other, o.noise]]
        assert o.p_earlier == pytest.approx(_brute_p(a, b), abs=1e-12), o
        assert o.p_later == pytest.approx(_brute_p(b, a), abs=1e-12), o
        assert o.p_floor == pytest.approx(1 / comb(len(a) + len(b), len(a)))
        assert (o.trials_active, o.trials_other) == (len(a), len(b))
    np.testing.assert_array_equal(
        [o.p_holm_earlier for o in orders], holm([o.p_earlier for o in orders])
    )
    np.testing.assert_array_equal(
        [o.p_holm_later for o in orders], holm([o.p_later for o in orders])
    )
    # M-NN-AMB moves an object later than M-NN-RMB in every trial but one pair: 1200, never,
    # 1500 against 300, 90, 600 are completely separated, the floor 1 / C(6, 3)
    later = next(
        o for o in orders if o.event == "object" and o.other == "M-NN-RMB" and o.noise == 0
    )
    assert (
        later.p_later == pytest.approx(1 / 20)
        and later.median_active == "1,500 (1,350 to > 1,500); never: 1"
    )


def test_discoveries_csv_round_trips_and_bad_cells_are_named(tmp_path):
    rows = _rows(STUDY)
    path = tmp_path / "discoveries.csv"
    path.write_text(to_csv(rows))
    back = read_discoveries(path)
    assert [
        {k: r[k] for k in ("architecture", "noise", "hand", "stick", "object", "interest")}
        for r in back
    ] == [
        {k: r[k] for k in ("architecture", "noise", "hand", "stick", "object", "interest")}
        for r in rows
    ]
    text = path.read_text().splitlines()
    path.write_text("\n".join([text[0], text[1].replace(",30,", ",3O,")]) + "\n")
    with pytest.raises(
        ValueError, match=r"line 2, stick: expected an iteration count or an empty cell, got '3O'"
    ):
        read_discoveries(path)
    path.write_text("condition,architecture\nRmB/noise-0,RmB\n")
    with pytest.raises(ValueError, match="missing"):
        read_discoveries(path)


def _script(*args):
    return subprocess.run(
        [sys.executable, SCRIPT, *map(str, args)],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )


def test_the_script_prints_the_table_and_writes_the_csv(tmp_path):
    (tmp_path / "discoveries.csv").write_text(to_csv(_rows(STUDY)))
    ran = _script(tmp_path, "--out", tmp_path / "order.csv")
    assert ran.returncode == 0, ran.stderr
    lines = ran.stdout.splitlines()
    assert lines[0].startswith("| event | noise | active |") and len(lines) == 2 + 15
    written = list(csv.DictReader(io.StringIO((tmp_path / "order.csv").read_text())))
    expected = list(csv.DictReader(io.StringIO(order_csv(discovery_order(_rows(STUDY))))))
    assert (
        written == expected
        and float(written[0]["p_earlier"]) == discovery_order(_rows(STUDY))[0].p_earlier
    )


def test_the_script_says_what_is_wrong_in_one_line(tmp_path):
    missing = _script(tmp_path / "nowhere")
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1
    assert (
        "nowhere: no such file (expected a report directory with discoveries.csv)" in missing.stderr
        and "Traceback" not in missing.stderr
    )
    passive = {k: v for k, v in STUDY.items() if k[0] in ("RmB", "M-NN-RMB")}
    (tmp_path / "discoveries.csv").write_text(to_csv(_rows(passive)))
    none = _script(tmp_path)
    assert none.returncode == 2 and "no active architecture" in none.stderr
    assert none.stderr.count("\n") == 1


@pytest.mark.parametrize("name", ["mujoco-tenth", "table1-controls"])
def test_committed_discovery_orders_are_what_their_discoveries_give(name):
    study = ROOT / "docs" / "results" / name
    computed = order_csv(discovery_order(read_discoveries(study / "discoveries.csv")))
    assert (study / "discovery_order.csv").read_text() == computed


def test_a_discoveries_csv_without_the_interest_column_tests_the_other_events_only(tmp_path):
    rows = [{k: v for k, v in r.items() if k != "interest"} for r in _rows(STUDY)]
    path = tmp_path / "discoveries.csv"
    path.write_text(to_csv(rows))
    orders = discovery_order(read_discoveries(path))
    assert {o.event for o in orders} == {"stick", "object"} and len(orders) == 12


def test_the_reports_paragraph_lists_what_passes_holm_in_either_direction():
    from macob.report.discovery_order import Order, order_lines

    base = dict(noise=0.0, active="M-NN-AMB", trials_active=7, trials_other=7, p_floor=2.9e-4)
    orders = [
        Order("object", other="RmB", median_active="1,386 (1,090 to 1,841.5)",
              median_other="199 (106 to 320)", p_earlier=1.0, p_later=2.9e-4,
              p_holm_earlier=1.0, p_holm_later=0.016, **base),
        Order("stick", other="RmB", median_active="152 (64.5 to 337)",
              median_other="71 (36 to 86)", p_earlier=0.001, p_later=0.99,
              p_holm_earlier=0.04, p_holm_later=1.0, **base),
        Order("stick", other="F-NN-RGB", median_active="1", median_other="2", p_earlier=0.5,
              p_later=0.5, p_holm_earlier=1.0, p_holm_later=0.05, **base),
    ]  # fmt: skip
    lines = order_lines(orders)
    assert "over the 3 comparisons in each direction. 2 pass at 0.05:" in lines[0]
    rows = [line for line in "\n".join(lines).splitlines() if line.startswith("| ")][1:]
    assert rows == [
        "| first object moved | No | M-NN-AMB | later | RmB | 1,386 (1,090 to 1,841.5) against "
        "199 (106 to 320) | 7 v 7 | 2.9e-04 | 0.016 |",
        "| first stick grasp | No | M-NN-AMB | earlier | RmB | 152 (64.5 to 337) against 71 (36 "
        "to 86) | 7 v 7 | 0.001 | 0.040 |",
    ]
    none = order_lines(orders[2:])
    assert none[0].endswith("None passes at 0.05 (the smallest adjusted p is 0.050).")
    assert order_lines([]) == []


def test_two_conditions_of_one_architecture_and_noise_are_kept_apart_and_named():
    rows = _rows({("RmB", 0.0): STUDY["RmB", 0.0], ("M-NN-AMB", 0.0): STUDY["M-NN-AMB", 0.0]})
    rows += [
        {**r, "condition": "M-NN-AMB-paper/noise-0", "stick": r["stick"] and r["stick"] + 1}
        for r in _rows({("M-NN-AMB", 0.0): STUDY["M-LWLR-AMB", 0.0]})
    ]
    rows = [
        {**r, "condition": "M-NN-AMB-code/noise-0"} if r["condition"] == "M-NN-AMB/noise-0" else r
        for r in rows
    ]
    stick = [(o.active, o.other) for o in discovery_order(rows) if o.event == "stick"]
    assert stick == [
        ("M-NN-AMB-code/noise-0", "RmB"),
        ("M-NN-AMB-code/noise-0", "M-NN-AMB-paper/noise-0"),
        ("M-NN-AMB-paper/noise-0", "RmB"),
    ]
