"""Every ```python block of README.md and docs/**/*.md runs as written.

The blocks of one file run in order, as one script, in a fresh working directory, in a new
Python process. An HTML comment just above a block changes how it is tested:

    <!-- docs-test: skip (why) -->                 not run (e.g. it needs a cluster)
    <!-- docs-test: shorten "OLD" -> "NEW" -->     run with OLD replaced by NEW (a long run
                                                   tested at a small scale; repeatable)
    <!-- docs-test: slurm; ... -->                 not run here: tests/test_slurm.py runs it

A file with a block that renders (the word "render" in its code) is skipped where headless
OpenGL is unavailable, as tests/test_envs_render.py decides.
"""

import csv
import os
import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
FENCE = re.compile(r"^([ \t]*)```python[ \t]*\n(.*?)^\1```[ \t]*$", re.MULTILINE | re.DOTALL)
MARKER = re.compile(r"<!--\s*docs-test:\s*(.*?)\s*-->\s*\Z", re.DOTALL)
SHORTEN = re.compile(r'shorten\s+"([^"]*)"\s*->\s*"([^"]*)"')


@dataclass
class Block:
    """One ```python block: where it starts (1-based line), its code, and how to test it."""

    path: Path
    line: int
    code: str
    skip: str | None = None

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def blocks(path: Path) -> list[Block]:
    """The ```python blocks of a Markdown file, with their docs-test markers applied."""
    text = path.read_text()
    found = []
    for match in FENCE.finditer(text):
        block = Block(path, text.count("\n", 0, match.start()) + 1, textwrap.dedent(match.group(2)))
        before = text[: match.start()].rstrip().rsplit("\n\n", 1)[-1]
        marker = MARKER.search(before)
        if marker:
            rule = marker.group(1)
            if rule.startswith("skip"):
                block.skip = rule[4:].strip(" ():") or "marked skip"
            elif rule.startswith("slurm"):
                block.skip = "it needs SLURM: tests/test_slurm.py runs it"
            else:
                pairs = SHORTEN.findall(rule)
                assert pairs, f"{block.where}: unknown docs-test marker {rule!r}"
                for old, new in pairs:
                    assert old in block.code, f"{block.where}: {old!r} is not in the block"
                    block.code = block.code.replace(old, new)
        found.append(block)
    return found


def rendering_available() -> bool:
    from macob import make_env
    from macob.envs import render

    try:
        render.render_frames(make_env("mujoco", seed=0), np.zeros(12), size=(16, 16))
    except render.RenderError:
        return False
    return True


def script(runnable: list[Block]) -> str:
    return "\n".join(f"# --- {b.where}\n{b.code}" for b in runnable)


def test_the_docs_have_python_blocks():
    assert (ROOT / "README.md") in DOCS and (ROOT / "docs" / "study.md") in DOCS
    assert any(blocks(ROOT / "README.md"))


def test_markers_are_read(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text(
        'text\n\n<!-- docs-test: shorten "n=100000" -> "n=10" -->\n```python\n'
        "n=100000\n```\n\n<!-- docs-test: skip (a cluster) -->\n```python\nboom\n"
        "```\n\n```python\nprint(n)\n```\n\n* a list item:\n\n  ```python\n"
        "  if n:\n      print(n)\n  ```\n"
    )
    found = blocks(doc)
    assert [(b.line, b.code, b.skip) for b in found] == [
        (4, "n=10\n", None),
        (9, "boom\n", "a cluster"),
        (13, "print(n)\n", None),
        (19, "if n:\n    print(n)\n", None),
    ]


@pytest.mark.parametrize("path", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_python_blocks_run(path, tmp_path):
    runnable = [b for b in blocks(path) if b.skip is None]
    if not runnable:
        pytest.skip(f"no runnable python block in {path.name}")
    renders = [b.where for b in runnable if "render" in b.code]
    if renders and not rendering_available():
        pytest.skip(f"no headless OpenGL here, and {renders[0]} renders")
    source = tmp_path / "docs_snippets.py"
    source.write_text(script(runnable))
    work = tmp_path / "cwd"
    work.mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]),
        "MPLBACKEND": "Agg",
    }
    done = subprocess.run(
        [sys.executable, str(source)],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, (
        f"the python blocks of {path.name} fail (blocks at "
        f"{', '.join(b.where for b in runnable)}):\n{done.stderr[-3000:]}"
    )


HEADLINE = "## The paper's study at its length"


def test_the_readme_headline_is_the_committed_full_length_report():
    """The README's headline table (Table I / II medians, macob against the paper, Table I's
    intervals) has exactly the numbers of docs/results/iros2016-tenth/table1.csv and
    table2.csv."""
    text = (ROOT / "README.md").read_text()
    assert HEADLINE in text
    section = text.split(HEADLINE, 1)[1].split("\n## ", 1)[0]
    rows = [
        line.strip("|").split("|")
        for line in section.splitlines()
        if line.startswith("| ") and not line.startswith("| architecture")
    ]
    table = ROOT / "docs" / "results" / "iros2016-tenth"

    def read(name):
        with open(table / name) as handle:
            return list(csv.DictReader(handle))

    expected = []
    for one, two in zip(read("table1.csv"), read("table2.csv"), strict=True):
        if int(one["trials"]) == 0:
            continue
        low, high = (float(one[k]) for k in ("median_ci_low", "median_ci_high"))
        ratio, r_low, r_high = (float(one[k]) for k in ("ratio", "ratio_ci_low", "ratio_ci_high"))
        expected.append(
            [
                one["architecture"],
                "no" if float(one["noise"]) == 0 else "0.1",
                one["trials"],
                one["median"],
                f"{low:.0f}-{high:.0f}",
                f"{ratio:.2f} ({r_low:.2f}-{r_high:.2f})",
                one["paper_median"],
                f"{float(two['NN']):.3f}",
                f"{float(two['paper_NN']):.3f}",
            ]
        )
    assert [[cell.strip() for cell in row] for row in rows] == expected
