"""Read a tool-use scene (items, kinds, positions, tolerances) from its MJCF file.

The MJCF model is the one source of the layout: both the kinematic reference environment and
the MuJoCo environment are built from the `Scene` this module extracts. The file is compiled
by MuJoCo itself, so defaults, angle units and nested frames are resolved exactly as the
simulator sees them. See `models/tool_arm_2d.xml` for the conventions (`item_*` texts and
`tolerance_*` numerics in `<custom>`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

ROLES = ("hand", "stick", "object", "animal", "static")
KINDS = ("magnetic", "hookloop")


class SceneError(ValueError):
    """A scene file is missing something the environments need."""


@dataclass(frozen=True)
class Arm:
    """The serial planar arm: link lengths (m) and rest orientation (units of pi)."""

    base: np.ndarray
    lengths: tuple[float, ...]
    angle_shift: float
    joints: tuple[str, ...]


@dataclass(frozen=True)
class Stick:
    """A stick grasped by its handle; its end attracts objects of the same kind."""

    name: str
    kind: str
    handle: np.ndarray
    angle: float
    length: float
    tolerance: float

    @property
    def end(self) -> np.ndarray:
        """Rest position of the stick end, (2,)."""
        return stick_end(self.handle, self.angle, self.length)


@dataclass(frozen=True)
class Item:
    """An object, animal or static item at its rest position."""

    name: str
    role: str
    kind: str | None
    position: np.ndarray
    tolerance: float


@dataclass(frozen=True)
class Scene:
    """Everything the environments need to know about one MJCF scene."""

    path: Path
    arm: Arm
    sticks: tuple[Stick, ...]
    items: tuple[Item, ...]
    order: tuple[str, ...]
    sample_steps: tuple[int, ...]
    sensory_bound: float
    animal_step_std: float
    components: tuple[str, ...] = ("x", "y")

    @property
    def objects(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "object")

    @property
    def animals(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "animal")

    @property
    def statics(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "static")

    def stick_of_kind(self, kind: str) -> Stick:
        for stick in self.sticks:
            if stick.kind == kind:
                return stick
        raise SceneError(f"{self.path.name}: no stick of kind {kind!r}")


def stick_end(handle: np.ndarray, angle, length: float) -> np.ndarray:
    """End position(s) of a stick: handle + length * (cos, sin)(pi * angle); broadcasts."""
    a = np.pi * np.asarray(angle)
    return handle + length * np.stack([np.cos(a), np.sin(a)], axis=-1)


def model_path(name: str) -> Path:
    """Path of a scene shipped with macob (`models/<name>.xml`)."""
    path = Path(str(resources.files("macob.models").joinpath(f"{name}.xml")))
    if not path.is_file():
        shipped = sorted(p.name[:-4] for p in resources.files("macob.models").iterdir()
                         if p.name.endswith(".xml"))
        raise SceneError(f"unknown scene {name!r}; shipped scenes: {', '.join(shipped)}")
    return path


def scene_name(path: Path) -> str:
    """How a trial records a scene: the shipped scene's name, or the file's absolute path."""
    path = Path(path).resolve()
    shipped = Path(str(resources.files("macob.models").joinpath(path.name))).resolve()
    return path.stem if shipped == path else str(path)


def _custom(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> dict[str, int]:
    return {mujoco.mj_id2name(model, obj, i): i for i in range(count)}


def _text(model: mujoco.MjModel, i: int) -> str:
    start = model.text_adr[i]
    raw = bytes(model.text_data[start:start + model.text_size[i]])
    return raw.rstrip(b"\x00").decode()


@functools.cache
def load_scene(path: str | Path = "tool_arm_2d") -> Scene:
    """Compile an MJCF scene and extract its items; `path` is a file or a shipped scene name."""
    path = Path(path)
    if path.suffix != ".xml":
        path = model_path(str(path))
    if not path.is_file():
        raise SceneError(f"scene file not found: {path}")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)

    texts = _custom(model, mujoco.mjtObj.mjOBJ_TEXT, model.ntext)
    numerics = _custom(model, mujoco.mjtObj.mjOBJ_NUMERIC, model.nnumeric)

    def numeric(name: str) -> np.ndarray:
        if name not in numerics:
            raise SceneError(f"{path.name}: missing <numeric name={name!r}> in <custom>")
        i = numerics[name]
        return model.numeric_data[model.numeric_adr[i]:model.numeric_adr[i] + model.numeric_size[i]]

    def body_xy(name: str) -> np.ndarray:
        return data.body(name).xpos[:2].copy()

    roles: dict[str, list[str]] = {}
    order = []
    for name, i in texts.items():
        if not name.startswith("item_"):
            continue
        words = _text(model, i).split()
        item = name[len("item_"):]
        if not words or words[0] not in ROLES:
            raise SceneError(f"{path.name}: {name} has role {words[:1]}; valid roles: {ROLES}")
        if words[0] in ("stick", "object") and (len(words) < 2 or words[1] not in KINDS):
            raise SceneError(f"{path.name}: {name} needs a kind among {KINDS}, got {words[1:]}")
        roles[item] = words
        order.append(item)
    if [n for n in order if roles[n][0] == "hand"] != ["hand"]:
        raise SceneError(f"{path.name}: exactly one item must have role 'hand'")

    joints, offsets = [], []
    body = "link1"
    while True:
        joints.append(model.joint(model.body(body).jntadr[0]).name)
        child = f"link{len(joints) + 1}"
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, child) < 0:
            break
        offsets.append(model.body(child).pos[:2])
        body = child
    offsets.append(model.site("hand").pos[:2])
    lengths = tuple(float(np.hypot(*v)) for v in offsets)
    arm = Arm(base=body_xy("link1"), lengths=lengths,
              angle_shift=float(np.arctan2(offsets[0][1], offsets[0][0]) / np.pi),
              joints=tuple(joints))

    sticks, items = [], []
    for name in order:
        role, kind = roles[name][0], (roles[name][1] if len(roles[name]) > 1 else None)
        if role == "hand":
            continue
        if role == "stick":
            handle = data.site(f"{name}_handle").xpos[:2].copy()
            xmat = data.body(name).xmat.reshape(3, 3)
            sticks.append(Stick(
                name=name, kind=kind, handle=handle,
                angle=float(np.arctan2(xmat[1, 0], xmat[0, 0]) / np.pi),
                length=float(np.linalg.norm(model.site(f"{name}_end").pos
                                            - model.site(f"{name}_handle").pos)),
                tolerance=float(numeric(f"tolerance_{name}")[0])))
        else:
            tolerance = float(numeric(f"tolerance_{name}")[0]) if role == "object" else 0.0
            items.append(Item(name=name, role=role, kind=kind, position=body_xy(name),
                              tolerance=tolerance))
    for array in [arm.base] + [s.handle for s in sticks] + [i.position for i in items]:
        array.setflags(write=False)
    steps = tuple(int(v) for v in numeric("sample_steps"))
    return Scene(path=path, arm=arm, sticks=tuple(sticks), items=tuple(items), order=tuple(order),
                 sample_steps=steps, sensory_bound=float(numeric("sensory_bound")[0]),
                 animal_step_std=float(numeric("animal_step_std")[0]))
