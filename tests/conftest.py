"""Shared fixtures: the default task's scene, a fresh world per test, the arm model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from executive.sim.scene import SceneLayout, build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec, SimSpec

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_TASK = ROOT / "tasks" / "electrolyte_transfer.yaml"


def default_doc() -> dict:
    doc, _ = load_yaml(DEFAULT_TASK)
    return doc


def scene_spec(**overrides) -> SceneSpec:
    """The default scene, with nested overrides: ``scene_spec(station={"sash": {"friction": 30.0}})``."""
    doc = default_doc()["scene"]

    def merge(base: dict, upd: dict) -> dict:
        out = dict(base)
        for k, v in upd.items():
            out[k] = merge(base.get(k, {}), v) if isinstance(v, dict) else v
        return out

    return validate(SceneSpec, merge(doc, overrides), str(DEFAULT_TASK))


def sim_spec() -> SimSpec:
    return validate(SimSpec, default_doc()["sim"], str(DEFAULT_TASK))


@pytest.fixture(scope="session")
def layout() -> SceneLayout:
    return build_scene(scene_spec())


def look_at(target: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """OpenCV's optical frame at ``eye`` looking at ``target``, image down as close to world down as it can be."""
    z = (target - eye) / np.linalg.norm(target - eye)
    y = np.array([0.0, 0.0, -1.0]) - (np.array([0.0, 0.0, -1.0]) @ z) * z
    y /= np.linalg.norm(y)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    X[:3, 3] = eye
    return X
