"""Render docs/lab_cell.png: the default task's cell, sash raised so the vessel shows.

    python docs/make_picture.py
"""

from __future__ import annotations

from pathlib import Path

from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec, SimSpec
from executive.sim.world import World

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "tasks" / "electrolyte_transfer.yaml"

if __name__ == "__main__":
    doc, _ = load_yaml(TASK)
    doc["scene"]["station"]["sash"]["initial_opening"] = 0.25
    scene, sim = validate(SceneSpec, doc["scene"], str(TASK)), validate(SimSpec, doc["sim"], str(TASK))
    with World(build_scene(scene), sim) as world:
        world.render(ROOT / "docs" / "lab_cell.png", width=960, height=600, yaw=-140.0, pitch=-24.0,
                     distance=1.9, target=(0.75, -0.05, 0.75))
