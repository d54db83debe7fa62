"""The report's tool-use video: the trial it shows and the line the report says about it.

`render_tool_use(conditions, path)` picks a trial, re-executes its first movements that moved
each tool and object in its environment without noise (`macob.report.montage`) and writes the
captioned montage; it returns one line of markdown, which says why when there is no video.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from macob.envs import make_env
from macob.evaluate.exploration import TABLE_SPACES
from macob.exploration.architectures import ARCHITECTURES
from macob.exploration.store import TrialStore
from macob.report import montage
from macob.report.results import ConditionResult, TrialResult
from macob.report.tables import noise_title
from macob.scene import resolve_scene

VIDEO = "tool_use.mp4"


def render_tool_use(conditions: Sequence[ConditionResult], path: Path, candidates: int = 20) -> str:
    """Render the tool-use montage (macob.report.montage) to an mp4; one line for the report.

    The trial: noise-free conditions first, modular architectures first (the paper's subject),
    then the one whose spaces of interest have the most cells reached (both objects moved
    first). Its first movements that moved each tool and
    object are re-executed in its environment without noise and shown if they still move it.
    """
    trials = [(r, t) for r in conditions for t in r.trials]
    if not trials:
        return "No finished trial, so there is no tool-use video."

    def preference(pair: tuple[ConditionResult, TrialResult]) -> tuple[bool, bool, int, int]:
        condition, cells = pair[0].condition, pair[1].cells
        return (
            condition.noise != 0,
            not ARCHITECTURES[condition.arch].modular,
            -sum(cells[s] > 1 for s in TABLE_SPACES),
            -sum(cells.values()),
        )

    result, trial = min(trials, key=preference)
    store = TrialStore(trial.path)
    config = store.config()["env"]
    name = config["env"]
    label = f"{result.condition.name} trial {trial.spec.index}"
    try:
        scene = resolve_scene(config, trial.path)
        options = {} if scene == "tool_arm_2d" else {"scene": scene}
        env = make_env(name, noise=0.0, dmp=config["dmp"], seed=0, **options)
    except Exception as error:  # noqa: BLE001 - the report says why in one line
        return f"Video not rendered: the {name} environment is unavailable ({error})."
    if not hasattr(env, "render_frames"):
        return f"Video not rendered: the {name} environment cannot render."
    arrays = store.load(("motor", "sensory"))
    segments = montage.discoveries(env, arrays["motor"], arrays["sensory"], candidates=candidates)
    if not segments:
        return f"No movement of {label} moves a tool or an object, so there is no video."
    noise = noise_title(result.condition.noise)
    title = f"{result.condition.arch} ({noise}), trial {trial.spec.index}"
    try:
        montage.write_montage(env, segments, path, title)
    except Exception as error:  # noqa: BLE001
        return f"Video not rendered: {type(error).__name__}: {error}."
    firsts = "; ".join(
        f"iteration {s.iteration + 1}: {', '.join(env.scene.label(n) for n in s.first)}"
        for s in segments
    )
    return (
        f"[{path.name}]({path.name}): {len(segments)} movements of {label}, the first that "
        f"moved each tool and object ({firsts}), re-executed without noise in the {name} "
        "environment, each captioned and held a moment."
    )
