"""executive — a pick-and-place task executive for a self-driving chemistry lab's mobile manipulator.

A UR5e + Robotiq Hand-E on a stationary Ridgeback opens a mixing station's sash, takes out a
vessel of electrolyte, places it in a holder, returns it and closes the sash, in PyBullet,
with the torque controller you choose. The public API, for scripts and notebooks::

    import executive as ex

    task = ex.load_task("tasks/electrolyte_transfer.yaml")   # a frozen, validated TaskSpec
    result = ex.run(task, controller="pid", seed=3)          # a RunResult
    result.success, [(s.name, s.reason) for s in result.steps], result.report()
    cmp = ex.compare(task, controllers=("mbsmc", "nmbsmc", "pid"), seed=7)
    print(cmp.outcomes())
    varied = ex.load_task("tasks/lab_variation.yaml")
    camp = ex.campaign(varied, episodes=100, report_dir="runs/lab")   # a CampaignResult
    camp.summary["controllers"]

A run is a pure function of (task, controller, seed): its inputs and result pickle, and no
state is carried from one run to the next in a process.

The package follows the data path, one layer per sub-package, each importing only the
layers before it: ``robot``/``outcome``/``errors`` → ``evaluation`` (pure metrics, tables,
plots) → ``task`` (task file → frozen spec) → ``sim`` (PyBullet world — the only module
that imports it —, scene, Pinocchio model, plant) → ``motion`` (poses, IK, collision,
RRT*, Ruckig, the trajectory type) → ``control`` (laws, the one control loop, tuning) →
``execution`` (state machine, steps, episode, monitors, runner, reports, compare, campaigns). Names here
load their modules on first use, so ``import executive`` stays light.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

if TYPE_CHECKING:  # pragma: no cover - for type checkers and readers only
    from executive.errors import ExecutiveError, SpecError
    from executive.outcome import Outcome, Reason
    from executive.execution.campaign import CampaignResult
    from executive.execution.compare import Comparison
    from executive.execution.result import RunResult, StepResult, SubResult
    from executive.execution.runner import Keyframes, Progress
    from executive.task.spec import TaskSpec

__all__ = [
    "CONTROLLERS",  # the registered controllers' names, in the paper's order
    "load_task",
    "run",
    "compare",
    "campaign",
    "TaskSpec",
    "RunResult",
    "StepResult",
    "SubResult",
    "Comparison",
    "CampaignResult",
    "Outcome",
    "Reason",
    "ExecutiveError",
    "SpecError",
]

_TYPES = {
    "CONTROLLERS": "executive.task.control",
    "TaskSpec": "executive.task.spec",
    "RunResult": "executive.execution.result",
    "StepResult": "executive.execution.result",
    "SubResult": "executive.execution.result",
    "Comparison": "executive.execution.compare",
    "CampaignResult": "executive.execution.campaign",
    "Outcome": "executive.outcome",
    "Reason": "executive.outcome",
    "ExecutiveError": "executive.errors",
    "SpecError": "executive.errors",
}


def __getattr__(name: str) -> Any:
    module = _TYPES.get(name)
    if module is None:
        raise AttributeError(f"module 'executive' has no attribute {name!r}")
    return getattr(importlib.import_module(module), "CONTROLLER_NAMES" if name == "CONTROLLERS" else name)


def load_task(path: str | Path) -> "TaskSpec":
    """Read and validate a task file (strict YAML → frozen :class:`TaskSpec`).

    Raises:
        SpecError: one line naming the file, the key path and what is wrong.
    """
    from executive.task.spec import load_task as _load

    return _load(path)


def run(task: "TaskSpec", *, controller: str | None = None, seed: int | None = None, gui: bool = False,
        progress: "Progress | None" = None, metrics: bool = True, keep_log: bool = True,
        keyframes: "Keyframes | None" = None) -> "RunResult":
    """Run every step of ``task`` once and return what happened, step by step.

    Args:
        task: from :func:`load_task` (or built in code).
        controller: ``"mbsmc"``, ``"nmbsmc"`` or ``"pid"``; default the task's. The task's gains
            apply when it names the same law, else the law's defaults.
        seed: overrides the task's seed (every random stream is spawned from it).
        gui: PyBullet's GUI, paced to real time (needs a display).
        progress: called as ``progress(path, event)`` on every state entry and exit.
        metrics: compute the whole-run and per-step metrics.
        keep_log: keep the per-cycle arrays in the result.
        keyframes: called as ``keyframes(episode, step_name)`` when each step ends.

    Returns:
        A :class:`RunResult`: ``success``, ``steps`` (reason, detail, times, metrics per step),
        ``report()`` (the ``report.json`` document). Expected failures are outcomes in it;
        only faults (a missing asset, a simulator that went away) raise :class:`ExecutiveError`.
    """
    from executive.execution.runner import run_task

    if seed is not None:
        task = task.with_seed(seed)
    return run_task(task, controller=controller, gui=gui, progress=progress, metrics=metrics, keep_log=keep_log,
                    keyframes=keyframes)


def compare(task: "TaskSpec", *, controllers: Sequence[str] | None = None, seed: int | None = None,
            report_dir: str | Path | None = None, keyframes: bool = True,
            log: Callable[[str], None] | None = None, gains: str = "nominal") -> "Comparison":
    """Run several controllers on the same task, seed and disturbances, and compare them.

    With ``report_dir`` it writes ``comparison.md``/``.csv``, plots, keyframes and each run's
    ``report.json`` there. The result's ``outcomes()`` and ``headline()`` are markdown tables.
    ``controllers`` defaults to every registered one; ``gains`` is the gain set each law runs
    with (``nominal`` or ``robust``, as in :func:`campaign`).
    """
    from executive.execution.compare import compare as _compare
    from executive.task.control import CONTROLLER_NAMES

    return _compare(task, controllers=CONTROLLER_NAMES if controllers is None else controllers, seed=seed, report_dir=report_dir, keyframes=keyframes, log=log,
                    gains=gains)


def campaign(task: "TaskSpec", *, episodes: int, report_dir: str | Path, controllers: Sequence[str] | None = None,
             gains: str = "nominal", workers: int | None = None, cluster: str | None = None,
             sequential: bool = False, progress: bool = False) -> "CampaignResult":
    """Run (or resume) a success-rate campaign: ``episodes`` scenes drawn from ``task.variation``, per controller.

    Episode *i* draws its scene and seed from (``task.seed``, *i*), so the records do not depend
    on ``workers``, order or machine. Each finished episode is appended to
    ``report_dir/episodes.jsonl`` at once; calling again with the same arguments resumes.
    ``summary.md``/``summary.json`` and ``plots/`` are written at the end (and on Ctrl-C).

    Args:
        controllers: default the task's own controller only.
        gains: ``"nominal"`` or ``"robust"`` (:mod:`executive.task.robust_gains`).
        workers: local worker processes (default: the cores available).
        cluster: a Dask scheduler's address (``tcp://host:8786``) instead of local processes.
        sequential: stop once every pair of controllers is decided (:mod:`executive.evaluation.sequential`).
        progress: a tqdm bar on stderr.

    Raises:
        CampaignError: ``report_dir`` holds another campaign. SpecError: a drawn scene breaks a rule.
    """
    from executive.execution.campaign import CampaignPlan, run_campaign

    names = (task.controller.name,) if controllers is None else tuple(controllers)
    plan = CampaignPlan(task=task, episodes=episodes, controllers=names, gains=gains, sequential=sequential)
    return run_campaign(plan, report_dir, workers=workers, cluster=cluster, progress=progress)
