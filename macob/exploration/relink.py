"""Point a trial at its scene file again after the trial or the file moved (hash checked)."""

from __future__ import annotations

from pathlib import Path

from macob.exploration.store import TrialStore
from macob.scene import SceneError, scene_record


def relink_scene(trial_dir: str | Path, scene: str | Path) -> bool:
    """Record `scene` as the trial's scene file if it is the same file (same SHA-256) as the one
    the trial ran on; returns whether config.json changed. A trial on a shipped scene, or a file
    with another hash, raises SceneError (nothing is written)."""
    store = TrialStore(trial_dir)
    config = store.config()
    env = config["env"]
    if "scene_sha256" not in env:
        raise SceneError(
            f"{trial_dir} ran on the shipped scene {env['scene']!r}, not on a "
            "scene file; --scene is for trials on a scene file"
        )
    path = Path(scene)
    if not path.is_file():
        raise SceneError(f"scene file not found: {path}")
    record = scene_record(path.resolve(), Path(trial_dir))
    if record.get("scene_sha256") != env["scene_sha256"]:
        raise SceneError(
            f"{path} is not the scene {trial_dir} ran on (its SHA-256 differs "
            "from config.json's scene_sha256)"
        )
    if record["scene"] == env["scene"]:
        return False
    store.write_config({**config, "env": env | record})
    return True
