"""When a trial discovers the hand, the sticks and the objects: the paper's developmental story.

The paper tells the active architectures' progression as hand, then sticks (near 10,000
iterations), then objects (near 20,000). A trial's database says when each first happened:

    hand     the first iteration whose movement ends with the hand away from its rest position
    stick    the first iteration that moves a stick (grasped: its end leaves its rest position)
    object   the first iteration that moves an object (a magnetic or hook-and-loop one)

each as an iteration count (1-based), None when it never happened; "moved" is a final position
more than MOVED (arm lengths) from the item's position after the rest command (all zeros),
executed in the trial's noise-free environment. For an architecture with an interest per module
(model babbling) also

    interest  the first iteration at which a stick module's interest exceeds the hand module's

    trial_discoveries(path) -> {event: iteration or None}
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from macob.evaluate.competence import evaluation_env
from macob.exploration.store import TrialStore
from macob.layout import SensoryLayout, layout_of
from macob.scene import Scene, load_scene, resolve_scene

EVENTS = ("hand", "stick", "object")
INTEREST = "interest"
MOVED = 1e-6


def _first(mask: np.ndarray) -> int | None:
    """The 1-based index of the first True of a (n,) mask, or None."""
    return int(np.argmax(mask)) + 1 if mask.any() else None


def first_moves(
    sensory: np.ndarray, rest: np.ndarray, layout: SensoryLayout, scene: Scene
) -> dict[str, int | None]:
    """{event: first iteration} of EVENTS for sensory (n, dim) outcomes in iteration order and
    the rest command's outcome rest (dim,)."""

    def moved(names: list[str]) -> np.ndarray:
        cols = [i for name in names for i in layout.final_position(name)]
        return np.any(np.abs(sensory[:, cols] - rest[cols]) > MOVED, axis=1)

    return {
        "hand": _first(moved(["hand"])),
        "stick": _first(moved([s.name for s in scene.sticks])),
        "object": _first(moved([o.name for o in scene.objects])),
    }


def interest_crossing(interest: np.ndarray, modules: Iterable[str], scene: Scene) -> int | None:
    """The first iteration (1-based) at which a stick module's interest exceeds the hand's, for
    interests (n, modules) in iteration order; None without a hand or stick module or a
    crossing."""
    names = list(modules)
    sticks = [names.index(s.name) for s in scene.sticks if s.name in names]
    if "hand" not in names or not sticks:
        return None
    return _first(interest[:, sticks].max(axis=1) > interest[:, names.index("hand")])


def trial_discoveries(path: str | Path) -> dict[str, int | None]:
    """{event: first iteration} of a finished trial directory: EVENTS, and INTEREST for an
    architecture with an interest per module (model babbling)."""
    store = TrialStore(path)
    config = store.config()
    scene = load_scene(resolve_scene(config["env"], path))
    layout = layout_of(scene)
    arrays = store.load(("sensory", "interest"))
    env = evaluation_env(config, path)
    rest = env.execute(np.zeros(env.motor_dim))
    found = first_moves(arrays["sensory"], rest, layout, scene)
    interest = arrays.get("interest")
    if interest is not None and interest.ndim == 2 and np.any(interest > 0):
        found[INTEREST] = interest_crossing(interest, config["modules"], scene)
    return found
