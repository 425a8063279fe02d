"""The malformed-input corpus: every bad task file is exit 2, one line naming the key path, bounded time and memory.

``tests/corpus/`` holds task files with one thing wrong each, named by what is wrong (the
first line of each says it). Hostile ones — oversized, alias bombs, deep nesting, huge
numbers, binary — are generated here at test time rather than committed. Every file goes
through :func:`executive.task.spec.load_task` in this process (time and ``tracemalloc`` peak
per file); a sample goes through the CLI in subprocesses (exit code, stderr, peak RSS).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from executive.errors import SpecError
from executive.task.reader import MAX_BYTES
from executive.task.spec import load_task

from conftest import DEFAULT_TASK, ROOT

CORPUS_DIR = ROOT / "tests" / "corpus"
TIME_LIMIT_S = 2.0
MEMORY_LIMIT = 200 * 2**20  #: bytes

#: file stem → a fragment the one-line message must contain (after ``file: ``).
CORPUS: dict[str, str] = {
    'empty_file': 'the file is empty',
    'not_yaml_braces': 'must be a string, got a mapping (complex key)',
    'unclosed_flow_sequence': 'not valid YAML',
    'tab_indentation': 'not valid YAML',
    'bad_indentation': 'not valid YAML',
    'duplicate_key': "duplicate key 'gravity'",
    'merge_key': 'merge keys are not supported',
    'integer_key': 'must be a string, got int',
    'null_key': 'must be a string, got null',
    'boolean_key': 'must be a string, got bool',
    'python_object_tag': 'unsupported tag',
    'custom_tag': 'unsupported tag',
    'second_document': 'expected a single document',
    'undefined_alias': 'undefined alias',
    'recursive_alias': 'recursive alias',
    'bad_int_tag': 'not a valid !!int',
    'anchor_twice': 'anchor defined twice',
    'top_level_list': 'top level must be a mapping',
    'top_level_scalar': 'top level must be a mapping',
    'top_level_null': 'the file is empty',
    'missing_scene': 'scene: required key is missing',
    'missing_steps': 'steps: required key is missing',
    'missing_bench_height': 'scene.bench.height: required key is missing',
    'missing_robot_home': 'scene.robot.home: required key is missing',
    'unknown_top_level_key': 'controler: unknown key, expected one of: seed, sim',
    'unknown_sash_key': 'scene.station.sash.fricton: unknown key',
    'unknown_gain': 'controller.gains.P4: unknown key, expected one of: P1, P2, P3',
    'unknown_pid_gain': 'controller.gains.P1: unknown key, expected one of: kp, ki, kd, derivative_cutoff',
    'obstacle_name_with_slash': 'scene.obstacles.../etc: is not a valid name',
    'string_for_gravity': "sim.gravity: must be a number, got string '9.81'",
    'yaml11_off_for_a_number': "scene.gripper.grip_force: must be a number, got string 'off'",
    'yaml11_yes_for_a_bool': "sim.sleeping: must be true or false, got string 'yes'",
    'bool_for_seed': 'seed: must be an integer, got boolean True',
    'float_for_seed': 'seed: must be an integer, got number 7.5',
    'list_for_bench': 'scene.bench: must be a mapping, got list',
    'string_for_steps': 'steps: must be a list, got string',
    'integer_step': 'steps[0]: must be a mapping, got integer 3',
    'nested_list_step': 'steps[0]: must be a mapping, got list',
    'unknown_step_name': "steps[1]: must be 'open_window'",
    'unknown_controller': "controller.name: must be one of mbsmc, nmbsmc, pid, ctc, pidg, got 'lqr'",
    'list_controller_name': "controller.name: must be one of mbsmc, nmbsmc, pid, ctc, pidg, got ['pid']",
    'string_gain': "controller.gains.P1: must be a number or a list, got string 'high'",
    'gain_three_values': 'controller.gains.P1: must have 6 items, got 3',
    'home_too_short': 'scene.robot.home: must have 6 items, got 3',
    'home_too_long': 'scene.robot.home: must have at most 6 items, got 7',
    'velocity_two_values': 'smoothing.velocity: must have 6 items, got 2',
    'policy_word': "failure_policy: must be 'abort' or {retry: N}, got 'abortx'",
    'policy_retry_word': 'failure_policy.retry: must be an integer from 1 to 10',
    'step_policy_word': "steps[0].on_failure: must be 'abort' or {retry: N}, got 'ignore'",
    'obstacles_as_list': 'scene.obstacles: must be a mapping, got list',
    'obstacle_xyz_two_values': 'scene.obstacles.ecms.xyz: must have 3 items, got 2',
    'inf_bench_size': 'scene.bench.size_xy[0]: must be a finite number, got inf',
    'inf_gravity': 'sim.gravity: must be a finite number, got inf',
    'nan_home': 'scene.robot.home[0]: must be a finite number, got nan',
    'nan_bench_center': 'scene.bench.center_xy[0]: must be a finite number, got nan',
    'nan_obstacle_xyz': 'scene.obstacles.ecms.xyz[1]: must be a finite number',
    'inf_station_yaw': 'scene.station.yaw: must be a finite number, got inf',
    'minus_inf_friction': 'scene.station.sash.friction: must be a finite number, got -inf',
    'overflowing_literal_gravity': 'sim.gravity: must be a finite number, got inf',
    'nan_gain': 'controller.gains.P3: must be a finite number, got nan',
    'inf_pulse_force': 'plant.pulses[0].force[0]: must be a finite number',
    'huge_gain': 'controller.gains.P1: must be ≤ 1e+06 1/s, got 1e+308',
    'huge_sash_mass': 'scene.station.sash.mass: must be ≤ 30 kg, got 1e+308',
    'zero_gravity': 'sim.gravity: must be ≥ 9.7 m/s², got 0.0',
    'gravity_times_ten': 'sim.gravity: must be ≤ 9.9 m/s², got 98.1',
    'negative_clearance': 'scene.holder.clearance: must be ≥ 0.0005 m, got -0.002',
    'micrometre_clearance': 'scene.holder.clearance: must be ≥ 0.0005 m, got 1e-06',
    'grip_force_out_of_range': 'scene.gripper.grip_force: must be ≤ 185 N, got 500.0',
    'time_step_one_second': 'sim.time_step: must be ≤ 0.01 s, got 1.0',
    'negative_time_step': 'sim.time_step: must be ≥ 0.0001 s, got -0.001',
    'tiny_bench': 'scene.bench.size_xy[0]: must be ≥ 0.5 m, got 0.1',
    'bench_three_metres_high': 'scene.bench.height: must be ≤ 1.5 m, got 3.0',
    'vessel_wider_than_the_gripper': 'scene.vessel.radius: must be < 0.04 m, got 0.05',
    'friction_five': 'scene.vessel.friction: must be ≤ 2, got 5.0',
    'negative_seed': 'seed: must be ≥ 0, got -1',
    'seed_beyond_64_bits': 'seed: must be < 18446744073709551616',
    'step_timeout_a_week': 'steps[0].timeout: must be ≤ 3600 s',
    'delay_hundred_cycles': 'plant.delay_cycles: must be ≤ 50, got 100',
    'encoder_noise_one_radian': 'plant.encoder_noise: must be ≤ 0.01 rad, got 1.0',
    'retry_eleven': 'failure_policy.retry: must be an integer from 1 to 10, got 11',
    'retry_zero': 'failure_policy.retry: must be an integer from 1 to 10, got 0',
    'spill_tilt_ninety': 'safety.spill_tilt_deg: must be < 90 °, got 90.0',
    'yaw_seven_radians': 'scene.station.yaw: must be ≤ 6.28319 rad, got 7.0',
    'handle_taller_than_the_gripper': 'scene.station.sash.handle_height: must be < 0.08 m, got 0.1',
    'home_elbow_beyond_limit': 'scene.robot.home[2]: must be ≤ 3.14159 rad, got 4.0',
    'obstacle_underground': 'scene.obstacles.ecms.xyz[2]: must be ≥ 0 m',
    'bench_far_away': 'scene.bench.center_xy[0]: must be ≤ 5 m, got 100.0',
    'empty_steps': 'steps: must have at least 1 item, got 0',
    'fill_above_rim': 'scene.vessel.fill_height: must be < the vessel height 0.095 m',
    'handle_longer_than_sash': 'scene.station.sash.handle_length: must be < the sash width 0.58 m, got 1.0',
    'initial_opening_beyond_travel': 'scene.station.sash.initial_opening: must be ≤ the sash travel 0.3 m, got 0.4',
    'window_opening_beyond_travel': 'cartesian.window_opening: must be ≤ the sash travel scene.station.sash.travel 0.3 m, got 0.5',
    'grasp_above_the_vessel': 'scene.vessel.grasp_height: the 21 mm pads must fit',
    'payload_in_a_task': 'plant.payload_mass: must be 0 in a task',
    'duplicate_step': 'steps: each step may appear once, repeated: open_window',
    'opening_above_the_roof': 'scene.station.opening_height: must leave a header',
    'holder_inside_ecms': "scene.holder.xy: the holder (108 mm plate) overlaps obstacle 'ecms'",
    'holder_inside_station': 'scene.holder.xy: the holder (108 mm plate) overlaps the station',
    'holder_on_the_vessel': 'scene.holder.xy: the holder (108 mm plate) overlaps the vessel',
    'holder_under_the_handle': 'scene.holder.xy: the holder (108 mm plate) overlaps the station',
    'holder_over_the_bench_edge': "scene.holder.xy: the holder's 108 mm plate must lie on the bench",
    'vessel_outside_station': 'scene.vessel.xy: must stand inside the station',
    'vessel_in_the_wall': 'scene.vessel.xy: must stand inside the station clear of its walls',
    'obstacle_inside_station': "scene.obstacles.shelf: obstacle 'shelf' overlaps the station",
    'obstacle_on_the_vessel': "scene.obstacles.lid: obstacle 'lid' overlaps the vessel",
    'obstacle_on_the_ridgeback': "scene.robot.base_xy: the Ridgeback (0.96 × 0.793 m) overlaps obstacle 'crate'",
    'obstacle_through_the_arm_at_home': "scene.obstacles.lamp: the box overlaps the robot's wrist",
    'ridgeback_under_the_bench': 'scene.robot.base_xy: the Ridgeback (0.96 × 0.793 m) overlaps the bench',
    'vessel_out_of_reach': "scene.vessel.xy: the vessel's grasp point is 1.325 m from the UR5e's shoulder",
    'holder_out_of_reach': "scene.holder.xy: the grasp point over the holder is 1.365 m from the UR5e's shoulder",
    'robot_turned_away': "scene.vessel.xy: the vessel's grasp point is 1.232 m",
    'socket_rim_above_the_pads': 'scene.holder.depth: the socket rim must stay below the finger pads',
    'opening_too_low_for_the_vessel': "scene.station.opening_height: grasp_vessel passes the vessel through the station's opening",
    'place_before_grasp': 'steps[1]: place_in_holder needs the vessel in the gripper, but grasp_vessel does not come before it',
    'return_before_place': 'steps[2]: return_vessel takes the vessel from the holder',
    'grasp_with_the_sash_closed': 'steps[0]: grasp_vessel needs the sash open',
    'grasp_with_the_sash_ajar': 'steps[0]: grasp_vessel needs the sash open',
    'close_a_closed_sash': 'steps[0]: close_window needs an open sash',
    'close_while_holding': 'steps[2]: close_window needs empty fingers',
    'return_after_closing': 'steps[4]: return_vessel needs the sash open: close_window comes before it',
    'window_opened_too_little': 'steps[1]: grasp_vessel needs the sash open: open_window raises the sash to cartesian.window_opening = 0.1 m',
}


def _hostile(tmp: Path) -> dict[str, tuple[Path, str]]:
    """Generated hostile inputs: name → (path, fragment of the message)."""
    base = DEFAULT_TASK.read_text()
    cases: dict[str, tuple[str | bytes, str]] = {
        "larger_than_1_mb": ("#" * (MAX_BYTES + 1), "the file is larger than 1 MB"),
        "valid_yaml_over_1_mb": (base + "# " + "x" * MAX_BYTES + "\n", "the file is larger than 1 MB"),
        "billion_laughs": ("a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 10)}]\n" for i in range(8)),
            "more than 20000 nodes with aliases expanded"),
        "alias_flood": ("a: &a 1\nb: [" + ", ".join(["*a"] * 200) + "]\n", "more than 100 aliases"),
        "deep_flow_nesting": ("seed: " + "[" * 10_000 + "]" * 10_000 + "\n", "nesting deeper than 50 levels"),
        "deep_block_nesting": ("".join(f"{'  ' * i}k{i}:\n" for i in range(80)) + "  " * 80 + "v: 1\n",
                               "nesting deeper than 50 levels"),
        "thirty_thousand_nodes": ("seed: [" + ", ".join(["1"] * 30_000) + "]\n", "more than 20000 nodes"),
        "fifteen_thousand_keys": ("sim:\n" + "".join(f"  k{i}: {i}\n" for i in range(15_000)),
                                  "more than 20000 nodes"),
        "key_of_100k_characters": (base + "? " + "k" * 100_000 + "\n: 1\n", "(100000 characters): unknown key"),
        "string_of_900k_characters": (base.replace("  - open_window\n", f"  - {'o' * 900_000}\n"), "steps[0]"),
        "integer_of_5000_digits": (base.replace("seed: 7", "seed: " + "9" * 5000), "integer has more than 4300 digits"),
        "float_literal_1e99999": (base.replace("gravity: 9.81", "gravity: 1e99999"), "sim.gravity: must be a finite number"),
        "random_binary": (bytes(range(256)) * 64, "not UTF-8 text"),
        "nul_byte": (base.replace("seed: 7", "seed: 7\x00"), "not valid YAML"),
        "unicode_direction_override_key": (base + "\u202escene: 1\n", "unknown key"),
    }
    out = {}
    for name, (content, expect) in cases.items():
        p = tmp / f"{name}.yaml"
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8")
        out[name] = (p, expect)
    out["a_directory"] = (tmp, "cannot read the file")
    if Path("/dev/zero").exists():
        out["dev_zero"] = (Path("/dev/zero"), "the file is larger than 1 MB")
    return out


_FORM = re.compile(r"^(?P<path>\S+): (?P<what>\S.*)$")  #: a key path has no spaces; file-level messages do
_GARBLED = ("Value error", "Input should", "function-after", "constrained-", "tuple[", "after validation",
            "Invalid JSON", "model_type", "[key]")


def _check_message(source: str, text: str, expect: str) -> None:
    """One line, ``file: key.path: what is wrong, got X`` (``file: what is wrong`` at file level), none of pydantic's labels."""
    assert "\n" not in text and "Traceback" not in text, text
    assert text.startswith(f"{source}: "), text
    rest = text[len(source) + 2:]
    assert expect in rest, (expect, rest)
    assert not any(g in rest for g in _GARBLED), rest
    assert not re.search(r"\.\s*must |\.: |\.(float|int|str|list|dict)\b[.:]", rest), rest  # a key glued to its message
    m = _FORM.match(rest)
    if m:  # a key path, then what is wrong and what was found
        what = m["what"]
        assert ", got " in what or what.startswith(("unknown key", "required key is missing")), rest


def test_the_corpus_holds_at_least_80_files_each_with_an_expected_message():
    """The corpus and its table stay one: a file without an expectation (or the reverse) is a mistake."""
    files = {p.stem for p in CORPUS_DIR.glob("*.yaml")}
    assert files == set(CORPUS), (files ^ set(CORPUS))
    assert len(files) >= 80


def _refused(path: Path) -> tuple[str, float, int]:
    """(SpecError message, CPU seconds, peak traced bytes) of loading ``path``, which must be refused.

    The time is this process's CPU time, in a pass of its own: wall-clock time moves with whatever else the
    machine runs, and tracemalloc's bookkeeping slows the allocations it counts several-fold.
    """
    t0 = time.process_time()
    with pytest.raises(SpecError) as info:
        load_task(path)
    cpu_s = time.process_time() - t0
    tracemalloc.start()
    try:
        with pytest.raises(SpecError):
            load_task(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return str(info.value), cpu_s, peak


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_every_corpus_file_is_rejected_in_one_line_naming_the_key_path(name: str):
    """A user's mistake is theirs to fix: one SpecError line that says where and what, within 2 s and 200 MB."""
    path = CORPUS_DIR / f"{name}.yaml"
    message, cpu_s, peak = _refused(path)
    _check_message(str(path), message, CORPUS[name])
    assert cpu_s < TIME_LIMIT_S and peak < MEMORY_LIMIT, (cpu_s, peak)


def test_every_generated_hostile_file_is_refused_in_bounded_time_and_memory(tmp_path: Path):
    """Size, alias, depth and node limits hold before anything large is built: ≤ 2 s and ≤ 200 MB each."""
    for name, (path, expect) in _hostile(tmp_path).items():
        message, cpu_s, peak = _refused(path)
        _check_message(str(path), message, expect)
        assert cpu_s < TIME_LIMIT_S and peak < MEMORY_LIMIT, (name, cpu_s, peak)


#: A sample through the CLI: one of each kind (reader, type, range, non-finite, layout, steps, hostile).
CLI_SAMPLE = ("not_yaml_braces", "python_object_tag", "unknown_gain", "string_gain", "inf_bench_size", "huge_sash_mass",
              "holder_inside_ecms", "place_before_grasp", "obstacle_through_the_arm_at_home", "yaml11_off_for_a_number")


#: Runs run_task.py as ``__main__`` and, at exit, writes the process's own peak RSS (VmHWM, reset at exec; a
#: child's ru_maxrss would include the forking pytest process's size) to the file named by $HWM_OUT.
_MEASURED = ("import atexit, os, runpy, sys\n"
             "def _hwm():\n"
             "    with open('/proc/self/status') as f, open(os.environ['HWM_OUT'], 'w') as out:\n"
             "        out.write(next(l for l in f if l.startswith('VmHWM')).split()[1])\n"
             "atexit.register(_hwm)\n"
             "sys.argv = sys.argv[1:]\n"
             "runpy.run_path(sys.argv[0], run_name='__main__')\n")


def _run_cli(path: Path) -> tuple[int, str, str, float, int]:
    """(exit code, stdout, stderr, wall s, peak RSS bytes) of ``run_task.py --task path --quiet``."""
    hwm = path.parent / f".{path.name}.hwm"
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", _MEASURED, str(ROOT / "run_task.py"), "--task", str(path), "--quiet"],
                       capture_output=True, text=True, cwd=ROOT, env={**os.environ, "HWM_OUT": str(hwm)}, timeout=60)
    elapsed = time.perf_counter() - t0
    rss = int(hwm.read_text()) * 1024  # kB
    hwm.unlink()
    return r.returncode, r.stdout, r.stderr, elapsed, rss


needs_proc = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="peak RSS is read from /proc")


@needs_proc
@pytest.mark.parametrize("name", CLI_SAMPLE)
def test_a_sample_through_the_cli_exits_2_with_one_line_on_stderr_and_nothing_else(name: str, tmp_path: Path):
    """The CLI adds its prefix and nothing else: exit 2, one stderr line, empty stdout, no traceback, bounded."""
    path = tmp_path / f"{name}.yaml"
    path.write_bytes((CORPUS_DIR / f"{name}.yaml").read_bytes())
    code, out, err, elapsed, rss = _run_cli(path)
    assert code == 2 and out == "", (code, out, err)
    assert len(err.splitlines()) == 1 and err.startswith("run_task.py: invalid task: "), err
    _check_message(str(path), err.strip().removeprefix("run_task.py: invalid task: "), CORPUS[name])
    assert elapsed < TIME_LIMIT_S + 1.0 and rss < MEMORY_LIMIT, (elapsed, rss)  # + interpreter start-up


@needs_proc
@pytest.mark.parametrize("name", ["billion_laughs", "deep_flow_nesting", "larger_than_1_mb", "integer_of_5000_digits"])
def test_hostile_files_through_the_cli_stay_within_2_s_and_200_mb(name: str, tmp_path: Path):
    """What a hostile file costs is bounded for the whole process, not only the loader: peak RSS and wall time."""
    path, expect = _hostile(tmp_path)[name]
    code, out, err, elapsed, rss = _run_cli(path)
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert expect in err
    assert elapsed < TIME_LIMIT_S + 1.0 and rss < MEMORY_LIMIT, (elapsed, rss)
