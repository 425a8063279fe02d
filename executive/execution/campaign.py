"""Success-rate campaigns: N episodes of a varied task per controller, in parallel, resumable, nothing lost.

:func:`run_campaign` plans the episodes, runs them on a backend (:mod:`executive.execution.pool`:
local worker processes, or a Dask scheduler) and writes, in the campaign directory ``DIR``::

    campaign.json              what this campaign is (task, variation, N, controllers, gains, seed,
                               code version) and its hash
    episodes.jsonl             one line per finished episode (EpisodeRecord), appended, flushed and
                               fsynced the moment it finishes
    episodes/<i>/task.yaml     the concrete task episode i ran (several controllers:
                               episodes/<i>/<controller>/task.yaml): `python run_task.py --task` replays it
    summary.json, summary.md   the statistics (executive.evaluation.campaign), at the end and on Ctrl-C
    plots/                     success rates, funnel, sensitivity, metric distributions

**Plan.** Episode *i* is the same scene and seed for every controller (a paired comparison;
:mod:`executive.task.draw`). All N scenes are drawn and validated before the first episode
runs: a drawn scene that breaks a rule is a :class:`~executive.errors.SpecError` (exit 2).

**Resume.** The campaign's hash covers the task (its variation included), N, the controllers,
the gain set and the code version (a hash of the package's sources). Run again on the same
``DIR`` with the same hash, it reads ``episodes.jsonl`` (a line cut short by a crash of the
parent is dropped), skips the episodes there and runs only the rest: a line is never
duplicated. A different campaign in a used ``DIR`` is a :class:`CampaignError` (exit 2).

**Sequential** (``sequential=True``): the campaign looks at its results after 25, 50, 75 and
100 % of N and stops once every pair of controllers is decided at α = 0.05
(:mod:`executive.evaluation.sequential`, which states the guarantee). It stops early only when
every pair was decided before the last look; once a pair needs the last look the campaign is at
its planned end, and it completes: the episodes running then finish and are recorded (and any
not started yet run), so nothing planned is dropped there.

**Crashes and Ctrl-C.** A worker that dies costs only its episode, recorded as
``worker_crashed`` (:mod:`executive.execution.pool`). The first Ctrl-C stops the campaign: running
episodes are dropped (a rerun redoes them), the finished ones are kept and summarised; further
Ctrl-Cs are ignored until the summary is written. An early sequential stop drops the running
episodes the same way (no decision needs them).
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.errors import ExecutiveError
from executive.evaluation.campaign import markdown, replay_command, summarize
from executive.evaluation.records import EpisodeRecord, json_safe
from executive.evaluation.sequential import decide, stops_early
from executive.execution.job import EpisodeJob, EpisodeOutput
from executive.execution.pool import DaskPool, LocalPool
from executive.task.draw import draw_episode, write_concrete
from executive.task.robust_gains import GAIN_SETS, controller_for
from executive.task.spec import TaskSpec

__all__ = ["CampaignError", "CampaignPlan", "CampaignResult", "code_version", "plan_jobs", "run_campaign",
           "write_summary", "read_records"]

_PACKAGE = Path(__file__).resolve().parents[1]


class CampaignError(ExecutiveError):
    """The campaign cannot start: its directory holds another campaign, or is not usable."""


def code_version() -> str:
    """A hash of the package's Python sources: results are only resumed under the code that made them."""
    h = hashlib.sha256()
    for p in sorted(_PACKAGE.rglob("*.py")):
        h.update(str(p.relative_to(_PACKAGE)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@dataclass(frozen=True)
class CampaignPlan:
    """What a campaign runs: ``episodes`` scenes of ``task`` for each of ``controllers``, under gain set ``gains``.

    The campaign seed is the task's ``seed`` (``--seed`` overrides it before the plan is made).
    """

    task: TaskSpec
    episodes: int
    controllers: tuple[str, ...]
    gains: str = "nominal"
    sequential: bool = False  #: stop once every pair of controllers is decided (executive.evaluation.sequential)

    def __post_init__(self) -> None:
        if self.sequential and len(self.controllers) < 2:
            raise ValueError("sequential: compares controllers, so it needs at least two")
        if self.episodes < 1:
            raise ValueError(f"episodes: must be ≥ 1, got {self.episodes}")
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise ValueError(f"controllers: must be distinct and at least one, got {self.controllers}")
        if self.gains not in GAIN_SETS:
            raise ValueError(f"gains: must be one of {', '.join(GAIN_SETS)}, got {self.gains!r}")

    @property
    def seed(self) -> int:
        return self.task.seed

    def identity(self) -> dict[str, Any]:
        """What the hash covers (also kept in ``campaign.json`` to say what differs)."""
        return {"task": self.task.model_dump(mode="json"), "episodes": self.episodes,
                "controllers": list(self.controllers), "gains": self.gains, "sequential": self.sequential,
                "code_version": code_version()}

    def hash(self) -> str:
        return hashlib.sha256(json.dumps(self.identity(), sort_keys=True).encode()).hexdigest()

    def task_file(self, index: int, controller: str) -> str:
        """The replay file of (index, controller), relative to the campaign directory."""
        return f"episodes/{index}/task.yaml" if len(self.controllers) == 1 else f"episodes/{index}/{controller}/task.yaml"

    def factors(self) -> list[dict[str, str]]:
        var = self.task.variation
        if var is None:
            return []
        out = [{"name": k, "distribution": f.describe(), "why": f.why} for k, f in var.factors.items()]
        for k, p in enumerate(var.pushes):
            out.append({"name": f"push[{k}]", "distribution": f"push during {p.step}: start {p.start} s, force {p.force} "
                                                              f"N, {p.duration} s, probability {p.probability:g}",
                        "why": p.why})
        return out


def plan_jobs(plan: CampaignPlan, directory: str | Path) -> list[EpisodeJob]:
    """Every (episode, controller) job, index-major (so a partial campaign stays balanced).

    Raises:
        SpecError: a drawn scene breaks a rule (key path, episode, what was drawn).
    """
    jobs = []
    for i in range(plan.episodes):
        draw = draw_episode(plan.task, plan.seed, i)
        for name in plan.controllers:
            task = draw.task.model_copy(update={"controller": controller_for(plan.task, name, plan.gains)})
            rel = plan.task_file(i, name)
            header = (f"episode {i} of the campaign in {directory} ({plan.task.source}, campaign seed {plan.seed}): "
                      f"{name}, {plan.gains} gains",
                      f"replay: {replay_command(str(directory), rel, video=False)}")
            task._source = str(Path(directory) / rel)
            jobs.append(EpisodeJob(i, name, plan.gains, task, draw.values, draw.pushes, rel, header))
    return jobs


def read_records(path: Path, *, repair: bool = False) -> list[EpisodeRecord]:
    """The records of ``episodes.jsonl``; a last line cut short (no newline) is dropped (and cut off if ``repair``).

    Raises:
        CampaignError: a complete line that is not a record.
    """
    if not path.exists():
        return []
    raw = path.read_bytes()
    end = raw.rfind(b"\n") + 1
    if end < len(raw) and repair:
        with path.open("r+b") as f:
            f.truncate(end)
            f.flush()
            os.fsync(f.fileno())
    out = []
    for n, line in enumerate(raw[:end].splitlines(), 1):
        if not line.strip():
            continue
        try:
            out.append(EpisodeRecord.from_json(json.loads(line)))
        except (ValueError, KeyError, TypeError) as exc:
            raise CampaignError(f"{path}: line {n} is not an episode record ({exc})") from None
    return out


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did: every record now in the directory, whether it is complete, the files."""

    records: list[EpisodeRecord] = field(default_factory=list)
    complete: bool = False  #: every episode is recorded, or a sequential campaign stopped early with every pair decided
    interrupted: bool = False
    stopped_early: bool = False  #: a sequential campaign stopped before its last look, every pair decided
    resumed: int = 0  #: records found from an earlier run
    summary: dict[str, Any] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    write_errors: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0


class _Stop:
    """SIGINT → a flag (no exception, so a record is never half-written): the first stops, later ones are ignored."""

    def __init__(self, log: Callable[[str], None]) -> None:
        self.requested, self.count, self.log, self._previous = False, 0, log, None

    def __enter__(self) -> "_Stop":
        try:
            self._previous = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread: no signal handling, nothing to restore
            self._previous = None
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)

    def _handle(self, signum: int, frame: Any) -> None:
        self.count += 1
        self.requested = True
        self.log("stopping: the running episodes are dropped (a rerun redoes them); finished ones are kept and "
                 "summarised" if self.count == 1 else "still stopping… (Ctrl-C again is ignored until the summary "
                                                      "is written)")


def _claim(directory: Path, plan: CampaignPlan) -> None:
    """Make ``directory`` this campaign's, or refuse: another campaign's results are never mixed in."""
    meta = directory / "campaign.json"
    if meta.exists():
        try:
            old = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise CampaignError(f"{meta}: unreadable ({exc})") from None
        if old.get("hash") == plan.hash():
            return
        new = plan.identity()
        differ = [k for k in ("task", "episodes", "controllers", "gains", "sequential", "code_version")
                  if old.get("identity", {}).get(k) != new[k]]
        raise CampaignError(f"{directory} holds another campaign (differs in: {', '.join(differ) or 'its hash'}); "
                            "use a new directory, or the same command to resume it")
    if (directory / "episodes.jsonl").exists():
        raise CampaignError(f"{directory} has episodes.jsonl but no campaign.json: not a campaign directory")
    directory.mkdir(parents=True, exist_ok=True)
    doc = {"hash": plan.hash(), "task": plan.task.source, "task_sha256": plan.task.sha256, "episodes": plan.episodes,
           "controllers": list(plan.controllers), "gains": plan.gains, "seed": plan.seed,
           "factors": plan.factors(), "identity": plan.identity()}
    tmp = meta.with_name(".campaign.json.tmp")
    tmp.write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    os.replace(tmp, meta)


def write_summary(directory: Path, plan: CampaignPlan, records: Sequence[EpisodeRecord], *, interrupted: bool,
                  shown_as: str | None = None, plots: bool = True, stopped_early: bool = False,
                  ) -> tuple[dict[str, Any], list[Path], list[str]]:
    """``summary.json``, ``summary.md`` and ``plots/`` for ``records``; returns (summary, files, write errors)."""
    meta = {"task": plan.task.source, "episodes": plan.episodes, "controllers": list(plan.controllers),
            "gains": plan.gains, "seed": plan.seed, "hash": plan.hash(), "directory": shown_as or str(directory),
            "steps": list(plan.task.labels), "factors": plan.factors(), "interrupted": interrupted,
            "sequential": plan.sequential, "stopped_early": stopped_early}
    summary = json_safe(summarize(records, meta))
    files, errors = [], []
    try:
        for name, text in (("summary.json", json.dumps(summary, indent=1, ensure_ascii=False, allow_nan=False) + "\n"),
                           ("summary.md", markdown(summary))):
            (directory / name).write_text(text, encoding="utf-8")
            files.append(directory / name)
        if plots and records:
            from executive.evaluation import plots as figures  # matplotlib only once something is drawn

            files += figures.campaign_figures(summary, directory / "plots")
    except OSError as exc:
        errors.append(f"{exc.strerror or exc} ({getattr(exc, 'filename', '') or directory})")
    return summary, files, errors


def run_campaign(plan: CampaignPlan, directory: str | Path, *, workers: int | None = None, cluster: str | None = None,
                 progress: bool = False, log: Callable[[str], None] | None = None,
                 episode_fn: Callable[[EpisodeJob], EpisodeOutput] | None = None,
                 stop: Callable[[], bool] | None = None, plots: bool = True) -> CampaignResult:
    """Run (or resume) a campaign in ``directory`` (module docstring).

    Args:
        workers: local worker processes (default: the cores available); ignored with ``cluster``.
        cluster: a Dask scheduler's address (``tcp://host:8786``) instead of local processes.
        progress: a tqdm bar on stderr (episodes done, successes per controller, ETA).
        log: one-line messages (stopping, crashes); default stderr.
        episode_fn: the function a worker runs (default :func:`executive.execution.job.run_episode`; tests crash it).
        stop: polled between episodes; True stops the campaign like Ctrl-C does (tests interrupt with it).

    Raises:
        CampaignError: ``directory`` holds another campaign. SpecError: a drawn scene breaks a rule.
        OSError: the scheduler cannot be reached, or the directory cannot be written.
    """
    wall0 = time.perf_counter()
    say = log or (lambda line: sys.stderr.write(f"run_task.py: {line}\n"))
    shown = str(directory)
    directory = Path(directory)
    jobs = plan_jobs(plan, shown)  # every scene drawn and validated before anything is written or run
    _claim(directory, plan)
    journal = directory / "episodes.jsonl"
    records = read_records(journal, repair=True)
    planned = {(j.index, j.controller) for j in jobs}
    seen: set[tuple[int, str]] = set()
    kept = []
    for r in records:  # never count a line twice, and only this plan's episodes
        if r.key in planned and r.key not in seen:
            seen.add(r.key)
            kept.append(r)
    records, resumed = kept, len(kept)
    pending = [j for j in jobs if (j.index, j.controller) not in seen]
    for j in pending:  # the replay file exists before the episode runs: a crash is reproducible too
        write_concrete(j.task, directory / j.task_file, header=j.header)
    backend = DaskPool(cluster, fn=episode_fn) if cluster else LocalPool(workers, fn=episode_fn)
    bar = _bar(plan, records, enabled=progress)
    # a sequential campaign stops early only if every pair was decided before the last look; at the last look it is
    # at its planned end and completes (stops_early): the episodes running then are the plan's, and are recorded
    decided = [plan.sequential and len(records) < len(jobs)
               and stops_early(decide(records, plan.controllers, plan.episodes))]
    with journal.open("a", encoding="utf-8") as out, _Stop(say) as halt:
        def done(job: EpisodeJob, output: EpisodeOutput) -> None:
            rec = output.record
            if output.task_yaml is not None:  # pushes happened: the file now holds them at their absolute times
                _atomic(directory / job.task_file, output.task_yaml)
            out.write(rec.line() + "\n")
            out.flush()
            os.fsync(out.fileno())
            records.append(rec)
            if rec.crashed:
                say(f"episode {rec.index} ({rec.controller}) crashed: {rec.steps[0].detail}; the campaign goes on")
            _tick(bar, plan, records)
            if (plan.sequential and not decided[0] and len(records) < len(jobs)
                    and stops_early(decide(records, plan.controllers, plan.episodes))):
                decided[0] = True
                say("every pair of controllers is decided before the last look: the sequential campaign stops here "
                    "(episodes still running are dropped; no decision needs them)")

        finished = backend.run(pending, done, lambda: halt.requested or decided[0] or (stop is not None and stop()))
        interrupted = not finished and not decided[0]
        if bar is not None:
            bar.close()
        summary, files, errors = write_summary(directory, plan, records, interrupted=interrupted, shown_as=shown,
                                               plots=plots, stopped_early=decided[0])
    return CampaignResult(records=records, complete=(finished and len(records) == len(jobs)) or decided[0],
                          interrupted=interrupted, stopped_early=decided[0],
                          resumed=resumed, summary=summary, files=[journal, *files], write_errors=errors,
                          wall_time_s=time.perf_counter() - wall0)


def _atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _bar(plan: CampaignPlan, records: Sequence[EpisodeRecord], *, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    bar = tqdm(total=plan.episodes * len(plan.controllers), initial=len(records), unit="episode", file=sys.stderr,
               dynamic_ncols=True, smoothing=0.1, desc="campaign")
    _tick(bar, plan, records, advance=False)
    return bar


def _tick(bar: Any, plan: CampaignPlan, records: Sequence[EpisodeRecord], *, advance: bool = True) -> None:
    if bar is None:
        return
    parts = []
    for c in plan.controllers:
        mine = [r for r in records if r.controller == c]
        parts.append(f"{c} {sum(r.success for r in mine)}/{len(mine)} ok")
    bar.set_postfix_str(" · ".join(parts), refresh=False)
    if advance:
        bar.update(1)
    else:
        bar.refresh()
