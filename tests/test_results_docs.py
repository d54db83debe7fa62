"""Every number in a results document's tables comes from the committed CSVs of its run.

    docs/results/quick.md's claims    docs/results/quick/mannwhitney.csv (the quick run's report)

(README.md's headline table against docs/results/iros2016-tenth/: tests/test_docs.py.)

A document's table is found by its header; each row is compared, cell by cell, with the value
the CSV gives, formatted as the document formats it.
"""

import csv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results"


def markdown_tables(text: str) -> list[list[list[str]]]:
    """The pipe tables of a markdown text: each a list of rows (header first), cells stripped,
    the separator row left out."""
    tables, rows = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= set("-: ") for c in cells):
                rows.append(cells)
        elif rows:
            tables.append(rows)
            rows = []
    return tables


def table_with(path: Path, header: list[str]) -> list[list[str]]:
    """The rows (without the header) of the one table of `path` with this header."""
    found = [t for t in markdown_tables(path.read_text()) if t[0] == header]
    assert len(found) == 1, f"{path.name}: {len(found)} tables with the header {header}"
    return found[0][1:]


def read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as file:
        return list(csv.DictReader(file))


def p_text(p: float) -> str:
    """A p-value as the documents write it: 3 decimals from 0.001, else 1 significant digit
    and an exponent; "< 1e-300" for 0 (below double precision)."""
    if p == 0:
        return "< 1e-300"
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


CENTRAL = [
    "table",
    "claim",
    "noise",
    "weakest pair, trials as units: p",
    "floor",
    "needed",
    "holds",
    "pooled values: largest p",
]
CLAIMS = {
    "modular pooled > non-modular pooled": "modular pooled vs non-modular pooled",
    "every modular > RmB": "every modular architecture vs RmB",
    "every modular > F-NN-RGB": "every modular architecture vs F-NN-RGB",
    "modular pooled < non-modular pooled": "modular pooled vs non-modular pooled",
    "every modular < RmB": "every modular architecture vs RmB",
    "every modular < F-NN-RGB": "every modular architecture vs F-NN-RGB",
}


def central_row(rows: list[dict], table: str, claim: str, noise: str) -> list[str]:
    """quick.md's row of one central claim from the report's mannwhitney.csv rows."""
    name, model = (table.split() + [""])[:2]
    pairs = [
        r
        for r in rows
        if r["source"] == "central"
        and r["table"] == name
        and r["model"] == model
        and r["claim"] == CLAIMS[claim]
        and (r["noise"] == "No") == (noise == "no")
    ]
    assert pairs, (table, claim, noise)
    weakest = max(pairs, key=lambda r: float(r["p_trials"]))
    p = p_text(float(weakest["p_trials"]))
    if len(pairs) > 1:  # the modular architecture of the weakest pair: more cells, less error
        p += f" ({weakest['lower'] if '<' in claim else weakest['higher']})"
    passed = sum(r["verdict"] != "no" for r in pairs)
    holds = (
        "yes"
        if passed == len(pairs)
        else "**no**"
        if len(pairs) == 1
        else f"**{passed} of {len(pairs)} pairs**"
    )
    needed = f"< {float(weakest['threshold']):g}"
    return [
        table,
        claim,
        noise,
        p,
        p_text(float(weakest["smallest_p_trials"])),
        needed,
        holds,
        p_text(max(float(r["p_pooled"]) for r in pairs)),
    ]


def test_the_quick_study_document_is_its_committed_csvs():
    run = RESULTS / "quick"
    if not (run / "mannwhitney.csv").is_file():
        pytest.skip(
            "docs/results/quick/ holds no CSVs of the quick run yet (its README.md "
            "says how to add them)"
        )
    rows = read_csv(run / "mannwhitney.csv")
    documented = table_with(RESULTS / "quick.md", CENTRAL)
    assert documented == [central_row(rows, *row[:3]) for row in documented]


def test_the_table_reader_finds_rows_and_skips_the_separator():
    text = "x\n\n| a | b |\n|---|:-:|\n| 1 | 2 |\n| 3 | 4 |\ntext\n| c |\n|---|\n| 5 |\n"
    assert markdown_tables(text) == [[["a", "b"], ["1", "2"], ["3", "4"]], [["c"], ["5"]]]
    assert [p_text(v) for v in (0.0, 0.0312, 9.7e-4, 1.0)] == [
        "< 1e-300",
        "0.031",
        "9.7e-04",
        "1.000",
    ]
