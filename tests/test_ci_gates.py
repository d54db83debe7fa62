"""`.ci/gates`, the checks of .ci/run, run as a real process over a bin/ of stand-in `ruff` and
`mypy` and a stand-in test command that exit with chosen codes: the linters run first, then the
tests; every check runs; the exit code is the first failure's (ruff check, ruff format --check,
mypy, the tests); and the tests' 5 (pytest collected no test) fails with a line saying so."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GATES = ROOT / ".ci" / "gates"
PATHS = "macob/ tests/ benchmarks/ examples/"


def _bin(tmp_path: Path, check: int = 0, format_check: int = 0, mypy: int = 0) -> Path:
    """A bin/ whose ruff and mypy log their arguments to calls.log and exit with the codes."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "calls.log"
    (bin_dir / "ruff").write_text(
        "#!/usr/bin/env bash\n"
        f'echo "ruff $*" >> {log}\n'
        f'if [ "$1" = format ]; then exit {format_check}; fi\n'
        f"exit {check}\n"
    )
    (bin_dir / "mypy").write_text(f'#!/usr/bin/env bash\necho "mypy $*" >> {log}\nexit {mypy}\n')
    for tool in ("ruff", "mypy"):
        (bin_dir / tool).chmod(0o755)
    return bin_dir


def _gates(tests_status: int, bin_dir: Path) -> subprocess.CompletedProcess[str]:
    """.ci/gates with a test command that logs "tests" and exits with `tests_status`."""
    log = bin_dir.parent / "calls.log"
    command = ["bash", "-c", f"echo tests >> {log}; exit {tests_status}"]
    return subprocess.run(
        [str(GATES), str(bin_dir), *command], capture_output=True, text=True, timeout=60
    )


def _calls(tmp_path: Path) -> list[str]:
    return (tmp_path / "calls.log").read_text().splitlines()


def test_all_gates_pass_and_run_in_order_linters_first(tmp_path: Path) -> None:
    done = _gates(0, _bin(tmp_path))
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert _calls(tmp_path) == [
        f"ruff check {PATHS}",
        f"ruff format --check {PATHS}",
        "mypy ",
        "tests",
    ]


def test_no_test_collected_fails_with_one_line(tmp_path: Path) -> None:
    done = _gates(5, _bin(tmp_path))
    assert done.returncode == 5
    assert done.stderr.splitlines()[-1] == (
        "pytest collected no test: a test run that runs nothing fails"
    )
    assert len(_calls(tmp_path)) == 4


@pytest.mark.parametrize(
    ("tests_status", "codes", "expected"),
    [
        (1, {"check": 3, "format_check": 4, "mypy": 6}, 3),
        (1, {"format_check": 4, "mypy": 6}, 4),
        (1, {"mypy": 6}, 6),
        (1, {}, 1),
    ],
)
def test_the_exit_code_is_the_first_failure(
    tmp_path: Path, tests_status: int, codes: dict[str, int], expected: int
) -> None:
    done = _gates(tests_status, _bin(tmp_path, **codes))
    assert done.returncode == expected
    assert len(_calls(tmp_path)) == 4  # every check runs
    failed = [line for line in done.stderr.splitlines() if line.startswith("gate failed")]
    assert len(failed) == len(codes) + 1


def test_bad_usage_is_one_line(tmp_path: Path) -> None:
    done = subprocess.run([str(GATES), str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == "usage: .ci/gates BIN COMMAND...\n"
