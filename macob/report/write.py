"""`write_report(dir)`: the report's files, written into a sweep directory (and a link to its
hand-written `analysis.md`, if it has one); `main_summary(dir)`: the CLI's paragraph naming
them."""

from __future__ import annotations

import json
from pathlib import Path

from macob.atomic import read_json, write_json, write_text
from macob.evaluate.claims import central_claim_rows, paper_claim_rows
from macob.report.figures import (
    figure_competence,
    figure_end_positions,
    figure_exploration,
    figure_interests,
)
from macob.report.markdown import report_markdown
from macob.report.results import collect
from macob.report.tables import (
    competence_curve_rows,
    exploration_curve_rows,
    fidelity_rows,
    replay_rows,
    table_i_rows,
    table_ii_rows,
    to_csv,
    trial_rows,
)
from macob.report.video import VIDEO, render_tool_use
from macob.sweep_record import SWEEP_FILE

# A researcher's written reading of a study, kept in its directory; the report links it.
ANALYSIS = "analysis.md"


def write_report(out: str | Path, video: bool = True) -> Path:
    """Write report.md and its CSV / PNG / MP4 files into the sweep directory `out`."""
    out = Path(out)
    study, conditions = collect(out)
    models = study.evaluation.models
    t1, t2 = table_i_rows(conditions), table_ii_rows(conditions, models)
    central = central_claim_rows(conditions, models)
    tests = paper_claim_rows(conditions, models)
    fidelity = fidelity_rows(t1, t2)
    replay = replay_rows(conditions)
    c_curves = competence_curve_rows(conditions, models)
    files = {"table1.csv": t1, "table2.csv": t2, "fidelity.csv": fidelity,
             **({"replay.csv": replay} if replay else {}),
             "mannwhitney.csv": [{"source": "central", **r} for r in central]
             + [{"source": "paper", **r} for r in tests],
             "trials.csv": trial_rows(conditions, models),
             "exploration_curves.csv": exploration_curve_rows(conditions),
             "competence_curves.csv": c_curves}
    for name, rows in files.items():
        write_text(out / name, to_csv(rows))

    figures = {
        "fig3": figure_end_positions(conditions, out / "fig3_end_positions.png"),
        "fig4": figure_interests(conditions, out / "fig4_interests.png"),
        "exploration": figure_exploration(conditions, out / "exploration.png"),
        "competence": figure_competence(c_curves, conditions, models, out / "competence.png"),
    }
    if video:
        video_line = render_tool_use(conditions, out / VIDEO)
    else:
        video_line = "Video not rendered (disabled)."
    report = out / "report.md"
    write_text(report, report_markdown(
        study, conditions, models, t1=t1, t2=t2, fidelity=fidelity, central=central,
        tests=tests, figures=figures, video_line=video_line,
        history=read_json(out / SWEEP_FILE).get("runs", []), files=files, replay=replay,
        analysis=ANALYSIS if (out / ANALYSIS).is_file() else None))
    write_json(out / "report.json", {"figures": figures, "video": video_line,
                                     "files": list(files),
                                     "trials": sum(len(r.trials) for r in conditions)})
    return report


def main_summary(out: str | Path) -> str:
    """One paragraph naming where the report's tables and figures are."""
    out = Path(out)
    info = json.loads((out / "report.json").read_text())
    figures = [name for name in info["figures"].values() if name]
    return (f"report: {out / 'report.md'} ({info['trials']} trials)\n"
            f"tables: {', '.join(str(out / f) for f in info['files'][:3])}\n"
            f"figures: {', '.join(str(out / f) for f in figures)}\n"
            f"video: {info['video']}")
