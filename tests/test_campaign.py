"""Campaigns: nothing lost (JSONL per episode, resume, Ctrl-C, crashes), results independent of where they ran,
exact replays, the summary's statistics, and the success-rate regression floor.

The fast tests replace the episode function by scripted ones (no simulator: a segfault, a
SIGKILL, an exception, plain records) and run them through the real local pool. The slow ones
run real episodes: small campaigns of ``open_window`` alone (≈ 3 s an episode) for determinism,
resume and replay, and one campaign of the whole lab-variation loop for the regression floor.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import run_task
from executive.evaluation.campaign import summarize
from executive.evaluation.records import WALL_CLOCK, EpisodeRecord, StepRecord
from executive.evaluation.stats import compare_rates, wilson_interval
from executive.execution.campaign import CampaignError, CampaignPlan, read_records, run_campaign
from executive.execution.job import EpisodeJob, EpisodeOutput
from executive.task.spec import load_task

from conftest import ROOT

LAB = ROOT / "tasks" / "lab_variation.yaml"


def _open_window_text(push_probability: float = 0.5) -> str:
    """The lab variation on open_window alone (the push moved into that step): a 15 s episode."""
    text = LAB.read_text()
    steps = text[text.index("steps:"):text.index("failure_policy:")]
    return (text.replace(steps, "steps:\n  - open_window\n\n").replace("step: place_in_holder", "step: open_window")
            .replace("probability: 0.25", f"probability: {push_probability}"))


@pytest.fixture(scope="module")
def ow_task(tmp_path_factory):
    path = tmp_path_factory.mktemp("tasks") / "open_window_variation.yaml"
    path.write_text(_open_window_text())
    return load_task(path)


# ----------------------------------------------------------------------------- scripted episodes
def _fake(job: EpisodeJob) -> EpisodeOutput:
    """A record without a simulator: every third episode fails its first step."""
    ok = job.index % 3 != 0
    steps = tuple(StepRecord(s.name, "ok" if ok else ("tracking_error" if k == 0 else "skipped"), "" if ok else "late")
                  for k, s in enumerate(job.task.steps))
    return EpisodeOutput(EpisodeRecord(job.index, job.controller, job.gains, job.task.seed, dict(job.drawn), ok, steps,
                                       float(job.index), task_file=job.task_file, wall={"time_s": 0.01}))


def _segfault_on_1(job: EpisodeJob) -> EpisodeOutput:
    if job.index == 1:
        os.kill(os.getpid(), signal.SIGSEGV)
    return _fake(job)


def _oom_killed_on_2(job: EpisodeJob) -> EpisodeOutput:
    if job.index == 2:
        os.kill(os.getpid(), signal.SIGKILL)  # what the kernel's OOM killer does
    return _fake(job)


def _raises_on_0(job: EpisodeJob) -> EpisodeOutput:
    if job.index == 0:
        raise RuntimeError("a bug in the episode function")
    return _fake(job)


def _slow(job: EpisodeJob) -> EpisodeOutput:
    time.sleep(0.3)
    return _fake(job)


def _lines(directory: Path) -> list[dict]:
    return [json.loads(line) for line in (directory / "episodes.jsonl").read_text().splitlines()]


def _deterministic(directory: Path) -> list[dict]:
    """The records without their wall-clock field, in (index, controller) order."""
    out = []
    for d in _lines(directory):
        d.pop(WALL_CLOCK)
        out.append(d)
    return sorted(out, key=lambda d: (d["index"], d["controller"]))


def test_a_segfaulting_worker_costs_only_its_episode(ow_task, tmp_path: Path):
    """The process dies with SIGSEGV: that episode is worker_crashed with its signal and seed, the others run."""
    plan = CampaignPlan(ow_task, 5, ("mbsmc",))
    result = run_campaign(plan, tmp_path, workers=2, episode_fn=_segfault_on_1, plots=False, log=lambda s: None)
    assert result.complete and len(_lines(tmp_path)) == 5
    crashed = [r for r in result.records if r.crashed]
    assert [r.index for r in crashed] == [1]
    assert crashed[0].steps[0].reason == "worker_crashed" and "signal 11 (SIGSEGV)" in crashed[0].steps[0].detail
    assert crashed[0].seed == plan_seed(plan, 1)
    assert result.summary["controllers"]["mbsmc"]["crashed"] == 1


def plan_seed(plan: CampaignPlan, i: int) -> int:
    from executive.task.draw import episode_seed

    return episode_seed(plan.seed, i)


def test_a_worker_killed_for_memory_or_raising_is_recorded_and_the_campaign_goes_on(ow_task, tmp_path: Path):
    for fn, index, words in ((_oom_killed_on_2, 2, "signal 9 (SIGKILL)"), (_raises_on_0, 0, "RuntimeError: a bug")):
        d = tmp_path / fn.__name__
        result = run_campaign(CampaignPlan(ow_task, 4, ("mbsmc",)), d, workers=2, episode_fn=fn, plots=False,
                              log=lambda s: None)
        assert result.complete and len(_lines(d)) == 4
        (bad,) = [r for r in result.records if r.crashed]
        assert bad.index == index and words in bad.steps[0].detail


def test_every_finished_episode_is_one_line_at_once_and_a_rerun_resumes_without_duplicates(ow_task, tmp_path: Path):
    """Stop after two episodes (as Ctrl-C does), rerun: exactly N lines, the same as one uninterrupted campaign."""
    plan = CampaignPlan(ow_task, 6, ("mbsmc", "pid"))
    seen: list[int] = []

    def stop() -> bool:
        n = len((tmp_path / "a" / "episodes.jsonl").read_text().splitlines())
        seen.append(n)
        return n >= 2

    first = run_campaign(plan, tmp_path / "a", workers=2, episode_fn=_slow, stop=stop, plots=False, log=lambda s: None)
    assert first.interrupted and not first.complete and 2 <= len(_lines(tmp_path / "a")) < 12
    assert (tmp_path / "a" / "summary.md").exists() and first.summary["campaign"]["interrupted"]
    again = run_campaign(plan, tmp_path / "a", workers=2, episode_fn=_slow, plots=False, log=lambda s: None)
    assert again.complete and again.resumed == len(first.records) and len(_lines(tmp_path / "a")) == 12
    whole = run_campaign(plan, tmp_path / "b", workers=2, episode_fn=_slow, plots=False, log=lambda s: None)
    assert _deterministic(tmp_path / "a") == _deterministic(tmp_path / "b")
    assert len({(d["index"], d["controller"]) for d in _lines(tmp_path / "a")}) == 12 and whole.complete


def test_a_line_cut_short_by_a_crash_of_the_parent_is_dropped_and_redone(ow_task, tmp_path: Path):
    plan = CampaignPlan(ow_task, 3, ("mbsmc",))
    run_campaign(plan, tmp_path, workers=1, episode_fn=_fake, plots=False)
    journal = tmp_path / "episodes.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:2]) + "\n" + lines[2][:40])  # the parent died mid-write
    again = run_campaign(plan, tmp_path, workers=1, episode_fn=_fake, plots=False)
    assert again.resumed == 2 and len(_lines(tmp_path)) == 3 and again.complete


def test_a_different_campaign_in_a_used_directory_is_refused_with_what_differs(ow_task, tmp_path: Path, capsys):
    run_campaign(CampaignPlan(ow_task, 2, ("mbsmc",)), tmp_path, workers=1, episode_fn=_fake, plots=False)
    with pytest.raises(CampaignError, match="holds another campaign \\(differs in: episodes\\)"):
        run_campaign(CampaignPlan(ow_task, 3, ("mbsmc",)), tmp_path, workers=1, episode_fn=_fake, plots=False)
    with pytest.raises(CampaignError, match="differs in: task"):
        run_campaign(CampaignPlan(ow_task.with_seed(5), 2, ("mbsmc",)), tmp_path, workers=1, episode_fn=_fake)
    assert run_task.main(["--task", ow_task.source, "--episodes", "3", "--report", str(tmp_path), "--quiet"]) == 2
    assert "holds another campaign" in capsys.readouterr().err


def test_every_episode_has_its_replay_file_before_it_runs(ow_task, tmp_path: Path):
    plan = CampaignPlan(ow_task, 2, ("mbsmc", "pid"))
    run_campaign(plan, tmp_path, workers=1, episode_fn=_segfault_on_1, plots=False, log=lambda s: None)
    for i in range(2):
        for c in ("mbsmc", "pid"):
            task = load_task(tmp_path / "episodes" / str(i) / c / "task.yaml")
            assert task.controller.name == c and task.seed == plan_seed(plan, i) and task.variation is None


@pytest.mark.parametrize("argv,words", [
    (["--workers", "2"], "--workers: only for a campaign"),
    (["--episodes", "3"], "--episodes: needs --report DIR"),
    (["--episodes", "3", "--report", "d", "--video", "a.mp4"], "records no video"),
    (["--episodes", "3", "--report", "d", "--workers", "2", "--cluster", "tcp://h:8786"], "exclude each other"),
    (["--episodes", "3", "--report", "d", "--cluster", "h:8786"], "must be a scheduler address"),
    (["--episodes", "0", "--report", "d"], "--episodes: must be from 1"),
    (["--video", "a.avi"], "must be an .mp4 file"),
])
def test_campaign_flags_are_checked_strictly(argv, words, capsys):
    with pytest.raises(SystemExit) as info:
        run_task.main(argv)
    assert info.value.code == 2 and words in capsys.readouterr().err


def test_an_unreachable_scheduler_is_exit_2_in_one_line(ow_task, tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setattr("executive.execution.pool.DaskPool.connect",
                        lambda self: (_ for _ in ()).throw(OSError(f"cannot reach the Dask scheduler at {self.address}")))
    argv = ["--task", ow_task.source, "--episodes", "2", "--report", str(tmp_path), "--cluster", "tcp://127.0.0.1:1",
            "--quiet"]
    assert run_task.main(argv) == 2
    assert capsys.readouterr().err == "run_task.py: cannot reach the Dask scheduler at tcp://127.0.0.1:1\n"


# ----------------------------------------------------------------------------- the summary (pure)
def _record(i: int, c: str, ok: bool, reason: str = "tracking_error", **drawn) -> EpisodeRecord:
    steps = (StepRecord("open_window", "ok" if ok else reason, "" if ok else "why"),)
    return EpisodeRecord(i, c, "nominal", i, drawn, ok, steps, 1.0, task_file=f"episodes/{i}/{c}/task.yaml")


def test_the_summary_gives_wilson_and_clopper_pearson_and_the_exact_comparison():
    recs = [_record(i, "mbsmc", i != 3, x=float(i)) for i in range(20)] + \
           [_record(i, "pid", i % 2 == 0, x=float(i)) for i in range(20)]
    s = summarize(recs, {"controllers": ["mbsmc", "pid"], "steps": ["open_window"], "episodes": 20,
                         "directory": "out", "factors": []})
    m = s["controllers"]["mbsmc"]
    assert (m["successes"], m["n"]) == (19, 20) and m["wilson95"] == list(wilson_interval(19, 20))
    (cmp,) = s["comparisons"]
    assert (cmp["a"], cmp["b"]) == ("mbsmc", "pid")
    assert cmp["p_value"] == compare_rates(19, 20, 10, 20).p_value and cmp["supported"]
    assert cmp["paired"]["a_only"] == 9 and cmp["paired"]["b_only"] == 0
    (fail,) = s["controllers"]["mbsmc"]["failures"]
    assert fail["example"]["index"] == 3
    assert fail["example"]["replay"] == ("python run_task.py --task out/episodes/3/mbsmc/task.yaml "
                                         "--video out/videos/3-mbsmc.mp4")


def test_the_summary_says_when_the_data_does_not_support_a_difference():
    recs = [_record(i, "mbsmc", i % 4 != 0) for i in range(8)] + [_record(i, "pid", i % 3 != 0) for i in range(8)]
    s = summarize(recs, {"controllers": ["mbsmc", "pid"], "steps": ["open_window"], "episodes": 8, "factors": []})
    assert not s["comparisons"][0]["supported"]
    from executive.evaluation.campaign import markdown

    assert "not supported by the data" in markdown(s)


def test_a_gap_whose_raw_p_is_below_alpha_but_whose_holm_p_is_not_is_not_supported():
    """13/20 vs 7/20: one-sided p = 0.040, but both directions were declared, so Holm doubles it to 0.081.

    The rule before issue 18 read the raw p and called this supported: picking the direction from the
    data and testing only that one at α is a false claim in ≈ 2α of equal-rate campaigns.
    """
    recs = [_record(i, "mbsmc", i < 13) for i in range(20)] + [_record(i, "pid", i < 7) for i in range(20)]
    s = summarize(recs, {"controllers": ["mbsmc", "pid"], "steps": ["open_window"], "episodes": 20, "factors": []})
    (cmp,) = s["comparisons"]
    assert cmp["p_value"] == compare_rates(13, 20, 7, 20).p_value <= 0.05
    assert cmp["p_holm"] == pytest.approx(2 * cmp["p_value"]) and not cmp["supported"]
    assert cmp["p_b_greater"] == compare_rates(7, 20, 13, 20).p_value > 0.5


def test_the_summary_declares_both_directions_of_every_pair_and_may_support_either():
    """Declared before the data: both directions, so a pair named (nmbsmc, pid) can end "pid > nmbsmc"."""
    names = ["mbsmc", "nmbsmc", "pid"]
    recs = ([_record(i, "mbsmc", True) for i in range(20)] + [_record(i, "nmbsmc", i < 3) for i in range(20)]
            + [_record(i, "pid", i < 14) for i in range(20)])
    s = summarize(recs, {"controllers": names, "steps": ["open_window"], "episodes": 20, "factors": []})
    d = s["declared"]
    assert d["hypotheses"] == ["mbsmc > nmbsmc", "nmbsmc > mbsmc", "mbsmc > pid", "pid > mbsmc", "nmbsmc > pid",
                               "pid > nmbsmc"]
    assert d["text"].startswith("declared before the data: both directions of every pair (mbsmc vs nmbsmc, mbsmc "
                                "vs pid, nmbsmc vs pid), 6 one-sided Boschloo tests, Holm over the 6 at α = 0.05")
    last = s["comparisons"][-1]
    assert (last["a"], last["b"], last["winner"]) == ("nmbsmc", "pid", "pid") and last["supported"]
    assert last["claim"] == "pid succeeds more often than nmbsmc" and last["p_value"] == last["p_b_greater"]
    p = [c[k] for c in s["comparisons"] for k in ("p_a_greater", "p_b_greater")]
    from executive.evaluation.stats import holm

    assert [c["p_holm"] for c in s["comparisons"]] == [holm(p)[0], holm(p)[2], holm(p)[5]]
    from executive.evaluation.campaign import markdown

    md = markdown(s)
    assert "Declared before the data: both directions of every pair" in md
    assert "| pid succeeds more often than nmbsmc | 70.0 % vs 15.0 % |" in md


def test_a_sequential_campaign_has_one_verdict_per_claim_the_sequential_one():
    """The fixed-sample test beside the sequential table gave a second, contradicting verdict: it is left out."""
    recs = [_record(i, "mbsmc", True) for i in range(8)] + [_record(i, "pid", i % 2 == 0) for i in range(8)]
    s = summarize(recs, {"controllers": ["mbsmc", "pid"], "steps": ["open_window"], "episodes": 8, "factors": [],
                         "sequential": True})
    assert s["comparisons"] == [] and s["declared"]["design"] == "sequential, both directions"
    (d,) = s["sequential"]
    assert (d["decision"], d["look"], d["a_successes"], d["b_successes"]) == ("no difference shown", 3, 8, 4)
    from executive.evaluation.campaign import markdown

    md = markdown(s)
    assert "Boschloo p |" not in md and "## What the data supports (sequential)" in md
    assert "ran to its planned end, the last look (n = 8)" in md and "stopped early" not in md


def test_a_stop_at_the_last_look_is_the_planned_end_not_an_early_stop():
    """mbsmc > both others at the first look, nmbsmc vs pid undecided until the last: that is the planned end.

    N = 20 (looks after 5, 10, 15, 20); mbsmc always succeeds, the others never do. With mbsmc's last
    episode still running, every pair is settled, but the last one only at the last look.
    """
    from executive.evaluation.sequential import decide, settled, stops_early

    names = ["mbsmc", "nmbsmc", "pid"]
    recs = [_record(i, c, c == "mbsmc") for c in names for i in range(20) if (c, i) != ("mbsmc", 19)]
    ds = decide(recs, names, 20)
    assert [(d["decision"], d["look"]) for d in ds] == [("mbsmc > nmbsmc", 0), ("mbsmc > pid", 0),
                                                         ("no difference shown", 3)]
    assert settled(ds) and not stops_early(ds)
    early = [r for r in recs if r.controller != "nmbsmc" and r.index < 5]
    assert stops_early(decide(early, ["mbsmc", "pid"], 20))


def test_sensitivity_bins_a_number_and_groups_a_choice():
    recs = [_record(i, "mbsmc", i < 10, clearance=0.001 * i, delay=1 + (i % 2)) for i in range(20)]
    s = summarize(recs, {"controllers": ["mbsmc"], "steps": ["open_window"], "episodes": 20,
                         "factors": [{"name": "delay", "distribution": "choice [1, 2]"}]})
    sens = s["sensitivity"]["mbsmc"]
    assert len(sens["clearance"]["bins"]) == 4 and sens["clearance"]["spread"] == 1.0  # 20 // 5 quantile bins
    assert [b["label"] for b in sens["delay"]["bins"]] == ["1", "2"]


# ----------------------------------------------------------------------------- real episodes
@pytest.fixture(scope="module")
def reference(ow_task, tmp_path_factory):
    """4 open_window episodes of the varied cell on 1 worker: the campaign the others must equal."""
    d = tmp_path_factory.mktemp("ref")
    result = run_campaign(CampaignPlan(ow_task, 4, ("mbsmc",)), d, workers=1, plots=False)
    assert result.complete
    return d


@pytest.mark.slow
def test_the_same_campaign_on_two_workers_and_on_a_dask_cluster_gives_the_same_records(ow_task, reference, tmp_path):
    """Scenes, seeds and physics depend only on (campaign seed, i): not on worker count, order or backend."""
    from distributed import LocalCluster

    run_campaign(CampaignPlan(ow_task, 4, ("mbsmc",)), tmp_path / "two", workers=2, plots=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        run_campaign(CampaignPlan(ow_task, 4, ("mbsmc",)), tmp_path / "dask", cluster=cluster.scheduler_address,
                     plots=False)
    ref = _deterministic(reference)
    assert ref == _deterministic(tmp_path / "two") == _deterministic(tmp_path / "dask")
    assert any(d["pulses"] for d in ref)  # a push happened in some episode: the live scheduling is covered too


@pytest.mark.slow
def test_a_replay_file_reproduces_its_episode_exactly_pushes_included(reference):
    """`run_task.py --task DIR/episodes/<i>/task.yaml` is the episode: the same steps, times and metrics."""
    from executive.execution.runner import run_task

    rec = next(r for r in read_records(reference / "episodes.jsonl") if r.pulses)
    task = load_task(reference / rec.task_file)
    assert [p.t for p in task.plant.pulses][-1] == rec.pulses[-1]["t"]
    result = run_task(task, keep_log=False)
    assert result.sim_time_s == rec.sim_time_s
    assert [(s.name, s.reason.value, s.detail) for s in result.steps] == [(s.name, s.reason, s.detail) for s in rec.steps]
    from executive.evaluation.records import key_metrics

    assert {s.name: key_metrics(s.metrics) for s in result.steps} == dict(rec.metrics)


@pytest.mark.slow
def test_ctrl_c_keeps_what_finished_and_the_same_command_resumes_to_the_uninterrupted_result(ow_task, reference,
                                                                                           tmp_path):
    """The real CLI in a subprocess: SIGINT after the first line, exit 1 with a summary; rerun: exactly N lines."""
    d = tmp_path / "c"
    cmd = [sys.executable, str(ROOT / "run_task.py"), "--task", ow_task.source, "--episodes", "4", "--workers", "2",
           "--report", str(d), "--quiet"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not ((d / "episodes.jsonl").exists() and (d / "episodes.jsonl").read_text()):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.2)
    proc.send_signal(signal.SIGINT)  # a second Ctrl-C is ignored while the summary is written
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "stopping" in err and "interrupted:" in out and (d / "summary.md").exists()
    n = len(_lines(d))
    assert 1 <= n < 4 and json.loads((d / "summary.json").read_text())["campaign"]["interrupted"]
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"({n} from an earlier run)" in again.stdout
    assert _deterministic(d) == _deterministic(reference)


#: The floor for MBSMC's Wilson lower bound on tasks/lab_variation.yaml, episodes 0–11 of campaign seed 2026.
MBSMC_WILSON_FLOOR = 0.55


@pytest.mark.slow
def test_mbsmc_keeps_its_success_rate_on_the_lab_variation_and_beats_pid(tmp_path: Path):
    """The regression floor: 12 paired episodes of the whole loop, MBSMC and PID (nominal gains), two workers.

    Measured on this code (the first 12 scenes of the README's 100-episode campaign, guarded set-down): MBSMC
    12/12, Wilson 95 % lower bound 0.758; PID 3/12 — the four 2-cycle-delay sessions go unstable at the first
    look pose within 0.2 s (`not_localised` after `tracking_error`), four others chatter at the holder's look
    poses until the wrist F/T stop reads a 7–22 N contact, and one guarded descent stops on the rim. The floor,
    0.55, is what 10/12 gives (0.552): one or two failures after a harmless change pass, three fail CI.
    MBSMC > PID: Boschloo one-sided p = 4.4e-5 at n = 12, Holm 8.8e-5, so the summary's verdict (supported:
    Holm p ≤ 0.05) is asserted.
    """
    result = run_campaign(CampaignPlan(load_task(LAB), 12, ("mbsmc", "pid")), tmp_path, workers=2, plots=False)
    s = result.summary["controllers"]
    assert result.complete and s["mbsmc"]["crashed"] == s["pid"]["crashed"] == 0
    assert s["mbsmc"]["wilson95"][0] >= MBSMC_WILSON_FLOOR, s["mbsmc"]["failures"]
    (cmp,) = result.summary["comparisons"]
    assert (cmp["a"], cmp["winner"]) == ("mbsmc", "mbsmc") and cmp["supported"] and cmp["p_holm"] < 0.05, cmp


def _a_beats_b(job: EpisodeJob) -> EpisodeOutput:
    """mbsmc always succeeds, pid never: decided at the first look."""
    out = _fake(job)
    ok = job.controller == "mbsmc"
    steps = tuple(StepRecord(s.name, "ok" if ok else "tracking_error") for s in job.task.steps)
    rec = out.record
    return EpisodeOutput(EpisodeRecord(rec.index, rec.controller, rec.gains, rec.seed, rec.drawn, ok, steps, 1.0,
                                       task_file=rec.task_file))


def test_a_sequential_campaign_stops_once_every_pair_is_decided(ow_task, tmp_path: Path):
    """40 per arm planned, 10 / 10 vs 0 / 10 at the first look (p ≈ 1e-5 < Pocock's 0.0072): stop there."""
    plan = CampaignPlan(ow_task, 40, ("mbsmc", "pid"), sequential=True)
    result = run_campaign(plan, tmp_path, workers=2, episode_fn=_a_beats_b, plots=False, log=lambda s: None)
    (d,) = result.summary["sequential"]
    assert result.stopped_early and result.complete and not result.interrupted
    assert d["decision"] == "mbsmc > pid" and d["look"] == 0 and d["n"] == 10
    assert len(result.records) < 80
    from executive.evaluation.campaign import markdown

    assert "stopped early: every pair was decided" in markdown(result.summary)


def test_a_sequential_campaign_with_equal_controllers_runs_to_the_end_and_shows_no_difference(ow_task, tmp_path):
    plan = CampaignPlan(ow_task, 8, ("mbsmc", "pid"), sequential=True)
    result = run_campaign(plan, tmp_path, workers=2, episode_fn=_fake, plots=False, log=lambda s: None)
    assert not result.stopped_early and len(result.records) == 16
    assert result.summary["sequential"][0]["decision"] == "no difference shown"


def _mbsmc_wins_and_finishes_last(job: EpisodeJob) -> EpisodeOutput:
    """As :func:`_a_beats_b` (nmbsmc fails too), and mbsmc's last episode (19) is still running when the others end."""
    if (job.controller, job.index) == ("mbsmc", 19):
        time.sleep(1.5)
    return _a_beats_b(job)


def test_a_sequential_campaign_that_ends_at_its_last_look_records_the_episodes_still_running(ow_task, tmp_path):
    """nmbsmc vs pid is only settled at the last look: the planned end, so mbsmc's running episode 19 is kept.

    The reviewer's run: "stopped early" at its last look, 19 of 20 MBSMC episodes recorded. Here the
    two other pairs are decided at the first look, so the old rule stopped once nmbsmc and pid had
    their 20th episode and killed mbsmc's, still sleeping.
    """
    plan = CampaignPlan(ow_task, 20, ("mbsmc", "nmbsmc", "pid"), sequential=True)
    result = run_campaign(plan, tmp_path, workers=2, episode_fn=_mbsmc_wins_and_finishes_last, plots=False,
                          log=lambda s: None)
    assert not result.stopped_early and result.complete and not result.interrupted
    assert len(result.records) == len(_lines(tmp_path)) == 60
    assert [d["decision"] for d in result.summary["sequential"]] == ["mbsmc > nmbsmc", "mbsmc > pid",
                                                                     "no difference shown"]
    from executive.evaluation.campaign import markdown

    assert "ran to its planned end" in markdown(result.summary)
