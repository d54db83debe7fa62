"""Speed and memory figures of macob.learning: `pytest -m benchmark -s` (prints, never asserts)."""

import importlib.util
from pathlib import Path

import pytest


@pytest.mark.benchmark
def test_benchmark_learning():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_learning.py"
    spec = importlib.util.spec_from_file_location("bench_learning", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    rows = bench.main([])
    assert rows  # figures were produced (their values are not checked)
