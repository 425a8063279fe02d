"""Memory over a campaign worker's life: many episodes in one process, RSS after every 20.

    python bench/soak.py [--episodes 200] [--controller pid] [--steps open_window grasp_vessel ...]

Each episode is a fresh ``ex.run`` of the default task (a new seed each time, the log dropped,
as a campaign worker runs them). Prints the RSS after the first episode and after every 20th,
then a final JSON line: first-episode RSS, final RSS, growth after the first episode (total and
per episode) and the peak. The goal: ≤ 50 MB of growth over 200 episodes.
"""

from __future__ import annotations

import argparse
import gc
import json
import resource
import time
from pathlib import Path

import executive as ex

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def rss_mb() -> float:
    """The current resident set size (MB), from /proc (ru_maxrss is the peak)."""
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) / 1024 for line in f if line.startswith("VmRSS:"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--controller", default="pid")
    ap.add_argument("--steps", nargs="+", help="run only these steps (default: the task's)")
    args = ap.parse_args()
    task = ex.load_task(TASK)
    if args.steps:
        task = task.updated({"steps": args.steps})
    t0 = time.perf_counter()
    first = None
    series = []
    for i in range(args.episodes):
        r = ex.run(task, controller=args.controller, seed=i, keep_log=False)  # noqa: the public API
        del r
        gc.collect()
        if i == 0:
            first = rss_mb()
            print(f"episode 1: RSS {first:.1f} MB", flush=True)
        if (i + 1) % 20 == 0:
            now = rss_mb()
            series.append(round(now, 1))
            print(f"episode {i + 1}: RSS {now:.1f} MB (+{now - first:.1f} MB since the first), "
                  f"{time.perf_counter() - t0:.0f} s", flush=True)
    final = rss_mb()
    growth = final - first
    print(json.dumps({"episodes": args.episodes, "controller": args.controller, "rss_first_mb": round(first, 1),
                      "rss_final_mb": round(final, 1), "growth_mb": round(growth, 1),
                      "growth_per_episode_mb": round(growth / max(1, args.episodes - 1), 3),
                      "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                      "rss_every_20_mb": series, "wall_s": round(time.perf_counter() - t0, 1)}))


if __name__ == "__main__":
    main()
