"""Pick-and-place task executive for the self-driving chemistry lab's mobile manipulator.

The package follows the data path: YAML task → frozen spec → state machine → motion and
control → world (PyBullet, the only module that imports it) → report.
"""

from pathlib import Path as _Path

__all__ = ["ASSETS_DIR", "REPO_ROOT"]

#: The repository root (the project is installed editable, as the README says).
REPO_ROOT: _Path = _Path(__file__).resolve().parent.parent
#: The project's URDFs and meshes (``assets/`` at the repository root).
ASSETS_DIR: _Path = REPO_ROOT / "assets"
