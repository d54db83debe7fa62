"""Read a tool-use scene (items, kinds, positions, tolerances) from its MJCF file.

The MJCF model is the one source of the layout: both the kinematic reference environment and
the MuJoCo environment are built from the `Scene` this module extracts. The file is compiled
by MuJoCo itself, so defaults, angle units and nested frames are resolved exactly as the
simulator sees them. See `models/tool_arm_2d.xml` for the conventions (`item_*` texts and
`tolerance_*` numerics in `<custom>`).

A scene is planar or spatial: the numeric `space_dim` in `<custom>` (2 when absent) says how
many world coordinates each item reports (x, y or x, y, z), so the sensory layout, the modules
and the MuJoCo backend follow the model. The arm is read generically: its hinge joints are those
on the path from the root body to the `hand` site's body, in that order, with their world axes;
a segment runs from one jointed body's origin to the next (the last one to the hand). The
optional text `camera` names the model camera videos are rendered from (default "top").
`models/tool_arm_3d.xml` is the spatial scene.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

ROLES = ("hand", "stick", "object", "animal", "static")
KINDS = ("magnetic", "hookloop")
KIND_LABELS = {"magnetic": "magnetic", "hookloop": "hook-and-loop"}  # kinds in words
COMPONENTS = ("x", "y", "z")
SPACE_DIMS = (2, 3)


class SceneError(ValueError):
    """A scene file is missing something the environments need."""


@dataclass(frozen=True)
class Arm:
    """The serial arm, base to hand.

    base: (dim,) world position of the first segment's origin; lengths: segment lengths (m);
    angle_shift: rest orientation of the first segment, units of pi (in 2-D its angle in the
    plane, 0.5 = pointing up; in 3-D its elevation above the xy plane, 0.5 = vertical);
    joints: the hinge joints, base to hand; axes: (n_joints, 3) their world axes at rest.
    """

    base: np.ndarray
    lengths: tuple[float, ...]
    angle_shift: float
    joints: tuple[str, ...]
    axes: np.ndarray | None = None


@dataclass(frozen=True)
class Stick:
    """A stick grasped by its handle; its end attracts objects of the same kind.

    handle: (dim,) rest position; angle: azimuth of the rest direction in the xy plane, units of
    pi (the 2-D stick angle); direction: (dim,) unit rest direction, handle -> end; quat: (4,)
    rest orientation of the stick body in the world (MuJoCo's w, x, y, z).
    """

    name: str
    kind: str
    handle: np.ndarray
    angle: float
    length: float
    tolerance: float
    direction: np.ndarray | None = None
    quat: np.ndarray | None = None

    @property
    def end(self) -> np.ndarray:
        """Rest position of the stick end, (dim,)."""
        if len(self.handle) == 2:
            return stick_end(self.handle, self.angle, self.length)
        assert self.direction is not None  # (read from the model for every stick)
        return self.handle + self.length * self.direction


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
    """Everything the environments need to know about one MJCF scene.

    components: the world coordinates each item reports, ("x", "y") or ("x", "y", "z");
    camera: the model camera videos are rendered from.
    """

    path: Path
    arm: Arm
    sticks: tuple[Stick, ...]
    items: tuple[Item, ...]
    order: tuple[str, ...]
    sample_steps: tuple[int, ...]
    sensory_bound: float
    animal_step_std: float
    components: tuple[str, ...] = ("x", "y")
    camera: str = "top"

    @property
    def dim(self) -> int:
        """Spatial dimension of the scene: 2 (planar) or 3."""
        return len(self.components)

    @property
    def objects(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "object")

    @property
    def animals(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "animal")

    @property
    def statics(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.role == "static")

    def family(self, name: str) -> str:
        """What an item is, for figures: "hand", "stick", an object's kind ("magnetic",
        "hookloop"), "animal" or "static"."""
        if name == "hand":
            return "hand"
        if name in {s.name for s in self.sticks}:
            return "stick"
        for item in self.items:
            if item.name == name:
                return item.kind if item.role == "object" and item.kind else item.role
        raise SceneError(f"{self.path.name}: no item named {name!r}")

    def label(self, name: str) -> str:
        """An item's name for figures and captions: sticks by their kind ("magnetic stick")."""
        for stick in self.sticks:
            if stick.name == name:
                return f"{KIND_LABELS.get(stick.kind, stick.kind)} stick"
        return name

    def stick_of_kind(self, kind: str) -> Stick:
        for stick in self.sticks:
            if stick.kind == kind:
                return stick
        raise SceneError(f"{self.path.name}: no stick of kind {kind!r}")


def stick_end(handle: np.ndarray, angle: np.ndarray | float, length: float) -> np.ndarray:
    """End position(s) of a stick: handle + length * (cos, sin)(pi * angle); broadcasts."""
    a = np.pi * np.asarray(angle)
    return handle + length * np.stack([np.cos(a), np.sin(a)], axis=-1)


def models_dir() -> Path:
    """The folder of the shipped scenes: the installed `macob.models` package data, or the
    checkout's top-level `models/` when macob is imported from a source tree."""
    try:
        return Path(str(resources.files("macob.models")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "models"


def model_path(name: str) -> Path:
    """Path of a scene shipped with macob (`models/<name>.xml`)."""
    path = models_dir() / f"{name}.xml"
    if not path.is_file():
        shipped = sorted(p.stem for p in models_dir().glob("*.xml"))
        raise SceneError(f"unknown scene {name!r}; shipped scenes: {', '.join(shipped)}")
    return path


def scene_name(path: Path) -> str:
    """How a trial records a scene: the shipped scene's name, or the file's absolute path."""
    path = Path(path).resolve()
    shipped = (models_dir() / path.name).resolve()
    return path.stem if shipped == path else str(path)


def scene_sha256(path: str | Path) -> str:
    """The SHA-256 (hex) of a scene file's bytes (files it includes are not part of it)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def scene_record(path: Path, trial_dir: Path) -> dict:
    """How a trial's config.json records its scene: a shipped scene by its name ({"scene":
    "tool_arm_2d"}); another file by its path relative to the trial directory and its hash
    ({"scene": "../../my_scene.xml", "scene_sha256": ...}), so that a study moved with its
    scene still finds it, and one moved without it is still recognised by the hash."""
    name = scene_name(path)
    if not name.endswith(".xml"):
        return {"scene": name}
    relative = os.path.relpath(Path(path).resolve(), Path(trial_dir).resolve())
    return {"scene": Path(relative).as_posix(), "scene_sha256": scene_sha256(path)}


def resolve_scene(env_config: dict, trial_dir: str | Path) -> str:
    """The scene a trial ran on (a shipped name or a file path), from its config.json's "env"
    (`scene_record`). A recorded file that is missing or changed raises SceneError."""
    scene = env_config["scene"]
    if "scene_sha256" not in env_config:
        return scene
    path = Path(trial_dir) / scene
    if not path.is_file():
        raise SceneError(
            f"the scene of {trial_dir} is not at {scene} (relative to the trial); "
            "give its file with --scene (macob evaluate), which checks its hash"
        )
    if scene_sha256(path) != env_config["scene_sha256"]:
        raise SceneError(
            f"{path.resolve()} changed since the trial {trial_dir} ran on it (its "
            "SHA-256 differs from config.json's scene_sha256)"
        )
    return str(path.resolve())


def _custom(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> dict[str, int]:
    return {mujoco.mj_id2name(model, obj, i): i for i in range(count)}


def _text(model: mujoco.MjModel, i: int) -> str:
    start = model.text_adr[i]
    raw = bytes(model.text_data[start : start + model.text_size[i]])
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
        return model.numeric_data[
            model.numeric_adr[i] : model.numeric_adr[i] + model.numeric_size[i]
        ]

    dim = int(numeric("space_dim")[0]) if "space_dim" in numerics else 2
    if dim not in SPACE_DIMS:
        raise SceneError(f"{path.name}: space_dim must be 2 or 3, got {dim}")

    def body_position(name: str) -> np.ndarray:
        return data.body(name).xpos[:dim].copy()

    roles: dict[str, list[str]] = {}
    order = []
    for name, i in texts.items():
        if not name.startswith("item_"):
            continue
        words = _text(model, i).split()
        item = name[len("item_") :]
        if not words or words[0] not in ROLES:
            raise SceneError(f"{path.name}: {name} has role {words[:1]}; valid roles: {ROLES}")
        if words[0] in ("stick", "object") and (len(words) < 2 or words[1] not in KINDS):
            raise SceneError(f"{path.name}: {name} needs a kind among {KINDS}, got {words[1:]}")
        roles[item] = words
        order.append(item)
    if [n for n in order if roles[n][0] == "hand"] != ["hand"]:
        raise SceneError(f"{path.name}: exactly one item must have role 'hand'")

    arm = _read_arm(model, data, dim, path.name)
    sticks, items = [], []
    for name in order:
        role, kind = roles[name][0], (roles[name][1] if len(roles[name]) > 1 else None)
        if role == "hand":
            continue
        if role == "stick":
            handle = data.site(f"{name}_handle").xpos[:dim].copy()
            direction = data.site(f"{name}_end").xpos[:dim] - handle
            xmat = data.body(name).xmat.reshape(3, 3)
            sticks.append(
                Stick(
                    name=name,
                    kind=str(kind),
                    handle=handle,
                    angle=float(np.arctan2(xmat[1, 0], xmat[0, 0]) / np.pi),
                    length=float(
                        np.linalg.norm(
                            model.site(f"{name}_end").pos - model.site(f"{name}_handle").pos
                        )
                    ),
                    tolerance=float(numeric(f"tolerance_{name}")[0]),
                    direction=direction / np.linalg.norm(direction),
                    quat=data.body(name).xquat.copy(),
                )
            )
        else:
            tolerance = float(numeric(f"tolerance_{name}")[0]) if role == "object" else 0.0
            items.append(
                Item(
                    name=name,
                    role=role,
                    kind=kind,
                    position=body_position(name),
                    tolerance=tolerance,
                )
            )
    arrays = [arm.base, arm.axes] + [i.position for i in items]
    for array in arrays + [a for s in sticks for a in (s.handle, s.direction, s.quat)]:
        if array is not None:
            array.setflags(write=False)
    camera = _text(model, texts["camera"]) if "camera" in texts else "top"
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        raise SceneError(f"{path.name}: the video camera {camera!r} is not a camera of the model")
    steps = tuple(int(v) for v in numeric("sample_steps"))
    return Scene(
        path=path,
        arm=arm,
        sticks=tuple(sticks),
        items=tuple(items),
        order=tuple(order),
        sample_steps=steps,
        sensory_bound=float(numeric("sensory_bound")[0]),
        animal_step_std=float(numeric("animal_step_std")[0]),
        components=COMPONENTS[:dim],
        camera=camera,
    )


def _read_arm(model: mujoco.MjModel, data: mujoco.MjData, dim: int, file: str) -> Arm:
    """The arm chain: the hinge joints on the path from the root to the `hand` site's body."""
    hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hand")
    if hand < 0:
        raise SceneError(f"{file}: the arm needs a site named 'hand' on its last link")
    path, body = [], int(model.site_bodyid[hand])
    while body != 0:
        path.append(body)
        body = int(model.body_parentid[body])
    path.reverse()
    chain: list[int] = []
    joints: list[int] = []
    for body in path:
        ids = range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body])
        if not ids:
            if chain:
                raise SceneError(f"{file}: arm body {model.body(body).name!r} has no joint")
            continue
        if any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in ids):
            raise SceneError(
                f"{file}: the arm's joints must be hinges (body {model.body(body).name!r})"
            )
        chain.append(body)
        joints.extend(ids)
    if not chain:
        raise SceneError(f"{file}: the arm has no joint between the root and the hand site")
    # segment vectors in their parent frames: exact lengths (0.3, not 0.8 - 0.5)
    offsets = [model.body_pos[b] for b in chain[1:]] + [model.site_pos[hand]]
    lengths = tuple(math.hypot(*v) for v in offsets)
    first = (data.xpos[chain[1]] if len(chain) > 1 else data.site_xpos[hand]) - data.xpos[chain[0]]
    if dim == 2:
        shift = np.arctan2(first[1], first[0])
    else:
        shift = np.arctan2(first[2], np.hypot(first[0], first[1]))
    return Arm(
        base=data.xpos[chain[0], :dim].copy(),
        lengths=lengths,
        angle_shift=float(shift / np.pi),
        joints=tuple(model.joint(j).name for j in joints),
        axes=data.xaxis[list(joints)].copy(),
    )
