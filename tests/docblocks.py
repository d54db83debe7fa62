"""The fenced code blocks of the Markdown docs, with the docs-test markers that say how to run
them (tests/test_docs_shell.py runs the shell blocks, tests/test_slurm.py the SLURM ones).

An HTML comment just above a block:

    <!-- docs-test: shorten "OLD" -> "NEW" -->            run with OLD replaced by NEW (a long run
                                                          at a small scale; repeatable; 'OLD'
                                                          and 'NEW' in single quotes may hold ")
    <!-- docs-test: slurm; shorten "OLD" -> "NEW" -->     needs SLURM: tests/test_slurm.py runs it
                                                          on scripts/slurm-local.sh's cluster

A shell block with neither that cannot run on one machine is listed, with the reason, in the
test that would run it.

Shortened study files: `short/NAME.toml` is experiments/NAME.toml with one trial of 60
iterations per condition and 5 goals (`short_study`), written by the tests that run the blocks.
"""

from __future__ import annotations

import re
import textwrap
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
SHELLS = ("bash", "sh", "shell", "console")
FENCE = re.compile(r"^([ \t]*)```([a-z]+)[ \t]*\n(.*?)^\1```[ \t]*$", re.MULTILINE | re.DOTALL)
MARKER = re.compile(r"<!--\s*docs-test:\s*(.*?)\s*-->\s*\Z", re.DOTALL)
SHORTEN = re.compile(r"""shorten\s+(?:"([^"]*)"|'([^']*)')\s*->\s*(?:"([^"]*)"|'([^']*)')""")
SHORT = {"trials": 1, "iterations": 60, "checkpoint_every": 20, "goals": 5}


@dataclass
class Block:
    """One fenced block: where it starts (1-based line), its language, its code (the
    shortenings applied), and where it is run: "run" (here), "slurm" or "skip"."""

    path: Path
    line: int
    language: str
    code: str
    mode: str = "run"

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"

    @property
    def first(self) -> str:
        """The block's first line that is not a comment."""
        return next(
            (
                line.strip()
                for line in self.code.splitlines()
                if line.strip() and not line.lstrip().startswith("#")
            ),
            "",
        )


def blocks(path: Path, languages=SHELLS) -> list[Block]:
    """The fenced blocks of a Markdown file in `languages`, with their markers applied."""
    text = path.read_text()
    found = []
    for match in FENCE.finditer(text):
        if match.group(2) not in languages:
            continue
        block = Block(
            path,
            text.count("\n", 0, match.start()) + 1,
            match.group(2),
            textwrap.dedent(match.group(3)),
        )
        before = text[: match.start()].rstrip().rsplit("\n\n", 1)[-1]
        marker = MARKER.search(before)
        rule = marker.group(1) if marker else ""
        if rule.startswith("skip"):  # tests/test_docs.py's marker of a python block
            block.mode, rule = "skip", ""
        elif rule.startswith("slurm"):
            block.mode, rule = "slurm", rule[5:]
        pairs = [(a or b, c or d) for a, b, c, d in SHORTEN.findall(rule)]
        assert pairs or not rule.strip(" ;"), f"{block.where}: unknown docs-test marker {rule!r}"
        for old, new in pairs:
            assert old in block.code, f"{block.where}: {old!r} is not in the block"
            block.code = block.code.replace(old, new)
        found.append(block)
    return found


def short_study(name: str) -> str:
    """experiments/NAME.toml with every trial count, length and goal count made small (`SHORT`),
    in the study table and in every condition."""
    text = (ROOT / "experiments" / f"{name}.toml").read_text()
    for key, value in SHORT.items():
        text = re.sub(rf"^(\s*{key}\s*=\s*)[0-9_]+", rf"\g<1>{value}", text, flags=re.MULTILINE)
    return text


def workspace(folder: Path) -> Path:
    """A working directory for the blocks: `experiments`, `examples` and `scripts` of the
    checkout (linked), `short/` with every shipped study shortened."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("experiments", "examples", "scripts"):
        (folder / name).symlink_to(ROOT / name)
    (folder / "short").mkdir()
    for study in sorted((ROOT / "experiments").glob("*.toml")):
        (folder / "short" / study.name).write_text(short_study(study.stem))
    return folder
