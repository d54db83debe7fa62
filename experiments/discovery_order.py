"""Who discovers the tools first in a study, the trial as the unit: each active architecture
against each other one at the same noise, on the first stick grasp, the first object moved and
(model babbling) the interest crossing (`macob.report.discovery_order`). Reads a report
directory's discoveries.csv; prints a markdown table; --out writes the same as CSV.

    PYTHONPATH=$PWD python experiments/discovery_order.py docs/results/mujoco-tenth \
        [--out discovery_order.csv]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from macob.report.discovery_order import discovery_order, order_csv, order_table, read_discoveries

DISCOVERIES = "discoveries.csv"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report", type=Path, help="a report directory holding discoveries.csv")
    parser.add_argument("--out", type=Path, help="write the tests as CSV here too")
    args = parser.parse_args(argv)
    path = args.report / DISCOVERIES if args.report.is_dir() else args.report
    try:
        if not path.is_file():
            raise ValueError(
                f"{path}: no such file (expected a report directory with {DISCOVERIES})"
            )
        orders = discovery_order(read_discoveries(path))
        if not orders:
            raise ValueError(f"{path}: no active architecture (one that reads interest) to test")
    except ValueError as error:
        print(f"discovery_order: error: {error}", file=sys.stderr)
        return 2
    if args.out is not None:
        args.out.write_text(order_csv(orders))
    print(order_table(orders))
    return 0


if __name__ == "__main__":
    sys.exit(main())
