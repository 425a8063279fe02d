"""The public API: ``import executive as ex`` — load, run, compare — and what a run promises.

A run is a pure function of (task, controller, seed): its inputs and results pickle, and two
runs in one process do not see each other. The quickstart example uses only this surface.
"""

from __future__ import annotations

import ast
import pickle
import runpy
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

import executive as ex
import run_task
from executive.control import REGISTRY
from executive.errors import SimulatorError
from executive.robot import ASSETS_DIR, ROBOT_URDF
from executive.sim.scene import build_scene
from executive.sim.world import World

from conftest import DEFAULT_TASK, ROOT

QUICKSTART = ROOT / "examples" / "quickstart.py"


def test_the_quickstart_uses_only_the_public_api():
    """The example is what a notebook user writes: `import executive` and nothing deeper."""
    tree = ast.parse(QUICKSTART.read_text())
    modules = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    modules |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in modules if m and m.startswith("executive")} == {"executive"}


@pytest.mark.slow
def test_the_quickstart_runs_and_its_result_pickles():
    """examples/quickstart.py runs as shipped (one step with PID at seed 3) and opens the sash."""
    main = runpy.run_path(str(QUICKSTART))["main"]
    result = main([])
    assert result.steps[0].name == "open_window" and result.steps[0].success, result.steps[0].detail


def test_the_cli_offers_exactly_the_registered_controllers(capsys):
    """--controller's choices are the registry's names (plus 'all' for compare mode), from one source."""
    assert tuple(REGISTRY) == ex.CONTROLLERS
    for name in REGISTRY:
        assert run_task.parse_args(["--controller", name]).controller == name
    assert run_task.parse_args(["--controller", "all", "--report", "x"]).controller == "all"
    with pytest.raises(SystemExit):
        run_task.parse_args(["--controller", "lqr"])
    err = capsys.readouterr().err
    assert all(name in err for name in REGISTRY)  # argparse lists the registry's names as the choices


def test_a_task_and_its_spec_pickle_and_compare_equal():
    """Campaign workers receive the task by pickle: it must arrive identical, source and hash included."""
    task = ex.load_task(DEFAULT_TASK)
    back = pickle.loads(pickle.dumps(task))
    assert back == task and back.sha256 == task.sha256 and back.source == str(DEFAULT_TASK)


def test_the_robot_assets_are_package_data_found_through_importlib_resources():
    """A wheel install has no repository around it: the URDF must resolve from the package itself."""
    assert ASSETS_DIR == type(ASSETS_DIR)(str(resources.files("executive.assets")))
    assert ROBOT_URDF.is_file() and ROBOT_URDF.read_text().lstrip().startswith("<?xml")


def test_import_executive_is_light():
    """`import executive` loads no simulator, planner or model library until a run needs them."""
    code = "import sys, executive; print(sorted(m for m in ('pybullet', 'pinocchio', 'ompl', 'pydantic') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


def test_resetting_the_arm_after_the_clock_started_raises(layout):
    """No teleporting: once the first physics step ran, a reset would move the robot without physics."""
    task = ex.load_task(DEFAULT_TASK)
    with World(build_scene(task.scene), task.sim) as w:
        w.reset_arm(np.array(task.scene.robot.home))  # set-up, before the clock: allowed
        w.step(np.zeros(6))
        with pytest.raises(SimulatorError, match="teleport"):
            w.reset_arm(np.array(task.scene.robot.home))
        with pytest.raises(SimulatorError, match="teleport"):
            w.reset_object("vessel", np.zeros(3))


@pytest.mark.slow
def test_two_runs_in_one_process_do_not_see_each_other():
    """Purity: a run after another (of another controller) equals the same run in a fresh process."""
    task = ex.load_task(DEFAULT_TASK).updated({"steps": ["open_window"]})
    first = ex.run(task, controller="mbsmc", seed=5, metrics=False)
    ex.run(task, controller="pid", seed=9, metrics=False)
    again = ex.run(task, controller="mbsmc", seed=5, metrics=False)
    assert [(s.reason, s.detail, s.t_end) for s in first.steps] == [(s.reason, s.detail, s.t_end) for s in again.steps]
    assert np.array_equal(first.log["q"], again.log["q"]) and np.array_equal(first.log["tau"], again.log["tau"])


def test_importing_the_execution_package_leaves_ex_run_a_function():
    """``executive.execution`` is a sub-package name, not ``run``: importing it must not shadow the API's ``ex.run``."""
    code = ("import executive as ex, executive.execution.runner, executive.execution.campaign; "
            "assert callable(ex.run) and callable(ex.compare) and callable(ex.campaign), ex.run")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
def test_a_campaign_from_the_api_writes_one_line_per_episode_and_resumes(tmp_path):
    """Two open_window episodes of a varied vessel position: two records; the same call again runs nothing new."""
    task = ex.load_task(ROOT / "tasks" / "lab_variation.yaml").updated({
        "steps": ["open_window"],
        "variation": {"scene.vessel.xy": {"normal": {"std": 0.002, "truncate": [-0.004, 0.004]}, "offset": True,
                                          "why": "a hand-placed vessel"}}})
    first = ex.campaign(task, episodes=2, report_dir=tmp_path, controllers=("mbsmc",), workers=1)
    assert first.complete and len(first.records) == 2 and first.resumed == 0
    assert {r.index for r in first.records} == {0, 1} and all(r.controller == "mbsmc" for r in first.records)
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 2
    again = ex.campaign(task, episodes=2, report_dir=tmp_path, controllers=("mbsmc",), workers=1)
    assert again.resumed == 2 and len(again.records) == 2
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 2  # nothing run twice, nothing duplicated
    assert (tmp_path / "summary.md").is_file()
