"""The bounded, strict YAML 1.2 reader of task files (``executive/task/reader.py``).

Hostile inputs run in a fresh subprocess each, which reports its own time and peak RSS.
Most semantic tests run against both parsers: libyaml's (``CParser``) and PyYAML's pure one.
"""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from executive.errors import SpecError
from executive.task import reader as loader
from executive.task.reader import MAX_BYTES, MAX_DEPTH, MAX_NODES, load_yaml, load_yaml_text

HERE = Path(__file__).resolve().parent
MAIN = HERE.parent
TASKS = sorted((MAIN / "tasks").glob("*.yaml"))
TASK = MAIN / "tasks" / "electrolyte_transfer.yaml"


@pytest.fixture(params=["libyaml", "pure"], autouse=False)
def parser(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run a test with libyaml's parser and again with the pure-Python fallback."""
    if request.param == "pure":
        monkeypatch.setattr(loader, "_Parser", yaml.SafeLoader)
    else:
        assert yaml.__with_libyaml__ and loader._Parser is yaml.cyaml.CParser
    return request.param


def load(text: str) -> Any:
    return load_yaml_text(text, "t.yaml")


def fails(text: str) -> SpecError:
    """The one SpecError ``text`` raises; checks the message contract on the way."""
    with pytest.raises(SpecError) as info:
        load(text)
    return checked(info.value, "t.yaml")


def checked(err: SpecError, source: str) -> SpecError:
    text = str(err)
    assert "\n" not in text and text.startswith(f"{source}: "), text
    assert text == (f"{source}: {err.path}: {err.message}" if err.path else f"{source}: {err.message}")
    assert err.__cause__ is None and (err.__context__ is None or err.__suppress_context__)  # no chain
    return err


# ---------------------------------------------------------------------------------------------
# The shipped task files: same document as the project's current loader


def test_shipped_task_files_read_as_pyyaml_reads_them() -> None:
    """An independent reference: the shipped files use no YAML 1.1-only forms, so PyYAML's safe loader agrees."""
    for path in TASKS:
        doc, digest = load_yaml(path)
        assert doc == yaml.safe_load(path.read_text()), path
        assert digest == hashlib.sha256(path.read_bytes()).hexdigest()
    doc, _ = load_yaml(TASK)
    assert doc["plant"]["encoder_noise"] == 1.0e-5 and doc["seed"] == 7 and doc["steps"][0] == "open_window"


# ---------------------------------------------------------------------------------------------
# YAML 1.2 core schema


def test_scientific_notation_and_core_floats(parser: str) -> None:
    doc = load("a: 1e-4\nb: 4e1\nc: 1.0e308\nd: 1e+3\ne: .5\nf: -2.5E-3\ng: 1.\nh: +.5\ni: 1e999\n"
               "j: .inf\nk: -.Inf\nl: +.INF\nm: .nan\nn: .NaN\n")
    assert doc["a"] == 1e-4 and doc["b"] == 40.0 and doc["c"] == 1.0e308 and doc["d"] == 1000.0
    assert doc["e"] == 0.5 and doc["f"] == -2.5e-3 and doc["g"] == 1.0 and doc["h"] == 0.5
    assert all(type(doc[k]) is float for k in "abcdefghijklmn")
    assert doc["i"] == math.inf  # out of range: inf, left to the validator
    assert doc["j"] == doc["l"] == math.inf and doc["k"] == -math.inf
    assert math.isnan(doc["m"]) and math.isnan(doc["n"])


def test_core_ints(parser: str) -> None:
    doc = load("a: 7\nb: -3\nc: +4\nd: 0777\ne: 0o17\nf: 0x1F\ng: 007\nh: -0\n")
    assert doc == {"a": 7, "b": -3, "c": 4, "d": 777, "e": 15, "f": 31, "g": 7, "h": 0}
    assert all(type(v) is int for v in doc.values())
    assert load("a: 0b101\nb: -0x1F\nc: 0o8\nd: 1_000\ne: 1:20\nf: 0x\ng: '7'") == {
        "a": "0b101", "b": "-0x1F", "c": "0o8", "d": "1_000", "e": "1:20", "f": "0x", "g": "7"}


def test_yaml_1_1_booleans_stay_strings(parser: str) -> None:
    words = ["on", "off", "yes", "no", "y", "n", "Y", "N", "Yes", "No", "ON", "OFF", "tRUE"]
    doc = load("\n".join(f"k{i}: {w}" for i, w in enumerate(words)))
    assert list(doc.values()) == words
    doc = load("a: true\nb: True\nc: TRUE\nd: false\ne: False\nf: FALSE\ng: 'true'")
    assert doc == {"a": True, "b": True, "c": True, "d": False, "e": False, "f": False, "g": "true"}


def test_nulls_timestamps_and_strings(parser: str) -> None:
    doc = load("a: ~\nb: null\nc: Null\nd: NULL\ne:\nf: nULL\ng: 2001-12-14\nh: 2001-12-14t21:59:43.10-05:00\n"
               "i: ''\nj: \"null\"\nk: [a, 1, 1.5, ~]\n")
    assert doc == {"a": None, "b": None, "c": None, "d": None, "e": None, "f": "nULL", "g": "2001-12-14",
                   "h": "2001-12-14t21:59:43.10-05:00", "i": "", "j": "null", "k": ["a", 1, 1.5, None]}


def test_a_huge_integer_is_a_spec_error(parser: str) -> None:
    err = fails("sim:\n  seed: " + "9" * 5000 + "\n")
    assert err.path == "sim.seed" and "more than 4300 digits" in err.message and "5000 characters" in err.message
    assert load("a: " + "9" * 4300)["a"] == int("9" * 4300)
    assert fails("a: 0x" + "f" * 5000).path == "a"


def test_core_tags_are_allowed_and_checked(parser: str) -> None:
    doc = load("a: !!str 12\nb: !!int '7'\nc: !!float 1\nd: !!bool 'true'\ne: !!null ''\nf: !!seq [1]\n"
               "g: !!map {x: 1}\nh: !!float .5\n")
    assert doc == {"a": "12", "b": 7, "c": 1.0, "d": True, "e": None, "f": [1], "g": {"x": 1}, "h": 0.5}
    assert type(doc["c"]) is float
    assert fails("a: !!int abc").message == "not a valid !!int at line 1, column 4, got 'abc'"
    assert fails("a: !!bool yes").path == "a"
    assert fails("a: [!!float 0x1F]").path == "a[0]"
    assert fails("a: !!seq {b: 1}").message == "unsupported tag at line 1, column 4, got !!seq"


@pytest.mark.parametrize("tagged", [
    "!!python/object/apply:os.system [echo hi]", "!!python/object:os.system x", "!!python/name:os.system ''",
    "!foo x", "! x", "!!binary aGk=", "!!timestamp 2001-12-14", "!!set {a}", "!!omap [a: 1]",
    "!<tag:yaml.org,2002:python/none> x", "!!merge x"])
def test_other_tags_are_spec_errors(parser: str, tagged: str) -> None:
    err = fails(f"scene:\n  robot: {tagged}\n")
    assert err.path == "scene.robot" and err.message.startswith("unsupported tag at line 2, column 10, got !")


def test_a_tag_directive_cannot_smuggle_a_python_tag(parser: str) -> None:
    err = fails("%TAG !! tag:yaml.org,2002:python/\n---\na: !!none x\n")
    assert "got !!python/none" in err.message


# ---------------------------------------------------------------------------------------------
# Keys


def test_duplicate_keys_name_the_key_and_line(parser: str) -> None:
    err = fails("scene:\n  bench:\n    height: 0.75\n    size: 1\n    height: 0.8\n")
    assert err.path == "scene.bench"
    assert err.message == "duplicate key 'height' at line 5, column 5, got it a second time"
    assert fails("a: 1\na: 2").path == ""
    assert fails("a: [1, {b: 1, b: 1}]").path == "a[1]"
    assert fails("a: {'x': 1, x: 2}").message.startswith("duplicate key 'x' at line 1, column 13")


@pytest.mark.parametrize("text, path", [
    ("? [a, b]\n: 1\n", ""), ("[a, b]: 1", ""), ("a:\n  ? {x: 1}\n  : 2\n", "a"), ("a: [{[1]: 2}]", "a[0]")])
def test_complex_keys_are_spec_errors(parser: str, text: str, path: str) -> None:
    err = fails(text)
    assert err.path == path and "must be a string" in err.message and "(complex key)" in err.message


@pytest.mark.parametrize("key, got", [
    ("1", "int 1"), ("1.5", "float 1.5"), ("true", "bool True"), ("~", "null"), ("null", "null"),
    ("0x1F", "int 31"), ("!!int '3'", "int 3"), (".inf", "float inf")])
def test_non_string_keys_are_spec_errors(parser: str, key: str, got: str) -> None:
    err = fails(f"sim:\n  gains:\n    {key}: 3\n")
    assert err.path == "sim.gains" and err.message == f"mapping key at line 3, column 5 must be a string, got {got}"


def test_an_empty_key_is_null(parser: str) -> None:
    assert fails("a:\n  ? \n  : 3\n").message == "mapping key at line 2, column 4 must be a string, got null"


def test_string_looking_keys_are_fine(parser: str) -> None:
    assert load("'1': a\n\"true\": b\non: c\nyes: d\n!!str 2: e\n'<<': f") == {
        "1": "a", "true": "b", "on": "c", "yes": "d", "2": "e", "<<": "f"}
    assert fails("a: {<<: {b: 1}}").message == "merge keys are not supported at line 1, column 5, got <<"


# ---------------------------------------------------------------------------------------------
# Aliases, depth, structure


def test_a_few_aliases_work_and_share_the_value(parser: str) -> None:
    doc = load("base: &b {x: 1.0, y: 2}\nk: &s hello\nuse: [*b, *b, *s]\n")
    assert doc["use"] == [{"x": 1.0, "y": 2}] * 2 + ["hello"] and doc["use"][0] is doc["base"]


def test_alias_misuse_is_a_spec_error(parser: str) -> None:
    assert fails("a: *nope").message == "undefined alias at line 1, column 4, got *nope"
    assert fails("a: &x [1, [*x]]").path == "a[1][0]"
    assert "recursive alias" in fails("a: &x {b: *x}").message
    assert "anchor defined twice" in fails("a: &x 1\nb: &x 2").message
    assert "anchor defined twice" in fails("a: &x [&x 1]").message
    assert fails("a: *x\nb: &x 1").path == "a"  # an alias must follow its anchor


def billion_laughs() -> str:
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi", strict=True):
        lines.append(f"{name}: &{name} [{', '.join(['*' + prev] * 9)}]")
    return "\n".join(lines) + "\n"


#: A hostile file is rejected within this (s), the corpus's bound: expanded, these bombs are 10⁷–10⁹ nodes
#: (minutes and gigabytes), and 100 000 levels overflow the stack. (0.5 s failed on a slow 2-core machine.)
HOSTILE_BOUND_S = 2.0


def bomb(width: int, levels: int) -> str:
    """``width ** levels`` nodes once expanded, from ``width * (levels - 1)`` aliases."""
    lines = [f"l0: &l0 [{', '.join(['x'] * width)}]"]
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text", [billion_laughs(), bomb(9, 7), bomb(2, 60), bomb(100, 3)])
def test_anchor_bombs_fail_fast(parser: str, text: str) -> None:
    t0 = time.perf_counter()
    err = fails(text)
    assert time.perf_counter() - t0 < HOSTILE_BOUND_S
    assert err.path == "" and ("nodes with aliases expanded" in err.message or "aliases" in err.message)


def test_the_alias_count_is_bounded(parser: str) -> None:
    assert fails("a: &a x\nb: [" + ", ".join(["*a"] * 101) + "]").message.startswith("more than 100 aliases")
    assert len(load("a: &a x\nb: [" + ", ".join(["*a"] * 100) + "]")["b"]) == 100


@pytest.mark.parametrize("n", [100_000])
@pytest.mark.parametrize("form", ["[{}]", "[\n{}]", "{a: {}}", "- {}", "[{a: {}}]"])
def test_deep_nesting_is_a_spec_error(parser: str, form: str, n: int) -> None:
    open_, close = form.split("{}")
    text = open_ * n + ("x" if form == "- {}" else "") + close * n
    t0 = time.perf_counter()
    err = fails(text)
    assert time.perf_counter() - t0 < HOSTILE_BOUND_S
    assert err.path == "" and err.message.startswith(f"nesting deeper than {MAX_DEPTH} levels at line ")


def test_nesting_up_to_the_limit_works(parser: str) -> None:
    doc = load("[" * MAX_DEPTH + "]" * MAX_DEPTH)
    for _ in range(MAX_DEPTH - 1):
        doc = doc[0]
    assert doc == []
    assert fails("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1)).message == (
        f"nesting deeper than {MAX_DEPTH} levels at line 1, column {MAX_DEPTH + 1}")
    block = "".join(f"{'  ' * i}k{i}:\n" for i in range(MAX_DEPTH)) + "  " * MAX_DEPTH + "v\n"
    assert load(block)["k0"]["k1"]["k2"] is not None


def test_structure_errors(parser: str) -> None:
    assert fails("").message == "the file is empty"
    assert fails("# only a comment\n\n").message == "the file is empty"
    assert fails("a: 1\n---\nb: 2\n").message == "expected a single document, got a second one at line 2, column 1"
    assert fails("a: [1, 2\n").message.startswith("not valid YAML: ")
    assert fails("a: 'x\x00'").message.startswith("not valid YAML: ")
    assert load("[1, 2]") == [1, 2] and load("just text") == "just text"  # the caller's business


def test_syntax_errors_have_a_position(parser: str) -> None:
    msg = fails("a:\n  b: [1, 2\n  c: 3\n").message
    assert msg.startswith("not valid YAML: ") and " at line " in msg and ", column " in msg
    assert fails("é: 1\nb: 'x\x07'").message.endswith("at line 2, column 6, got character #x0007")


# ---------------------------------------------------------------------------------------------
# Files


def test_load_yaml_reads_bytes_and_hashes_them(tmp_path: Path) -> None:
    p = tmp_path / "t.yaml"
    p.write_bytes(b"a: 1\n")
    assert load_yaml(p) == ({"a": 1}, hashlib.sha256(b"a: 1\n").hexdigest())
    assert load_yaml(str(p))[0] == {"a": 1}


def test_file_errors(tmp_path: Path) -> None:
    cases = {"missing.yaml": None, "empty.yaml": b"", "latin1.yaml": b"name: caf\xe9\n",
             "utf16.yaml": "a: 1".encode("utf-16"), "dir": "dir"}
    for name, data in cases.items():
        p = tmp_path / name
        if data == "dir":
            p.mkdir()
        elif data is not None:
            p.write_bytes(data)
        with pytest.raises(SpecError) as info:
            load_yaml(p)
        err = checked(info.value, str(p))
        expected = {"missing.yaml": "cannot read the file (No such file or directory)",
                    "empty.yaml": "the file is empty", "latin1.yaml": "not UTF-8 text, got byte 0xe9 on line 1",
                    "utf16.yaml": "not UTF-8 text, got byte 0xff on line 1",
                    "dir": "cannot read the file (Is a directory)"}[name]
        assert err.path == "" and err.message == expected


def test_size_limit_is_exact(tmp_path: Path) -> None:
    p = tmp_path / "limit.yaml"
    p.write_bytes(b"a: " + b"x" * (MAX_BYTES - 4) + b"\n")  # exactly MAX_BYTES: accepted
    assert len(load_yaml(p)[0]["a"]) == MAX_BYTES - 4
    p.write_bytes(b"a: " + b"x" * (MAX_BYTES - 3) + b"\n")
    with pytest.raises(SpecError, match=r"the file is larger than 1 MB, got more than 1048576 bytes$"):
        load_yaml(p)


# ---------------------------------------------------------------------------------------------
# Hostile inputs: each in a fresh process, which reports its time and peak RSS

_RUNNER = textwrap.dedent("""
    import json, resource, sys, time
    sys.path.insert(0, sys.argv[2])
    from executive.errors import SpecError
    from executive.task.reader import load_yaml

    def status_mb(key):  # this process's own figures (ru_maxrss keeps the forking parent's peak)
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) / 1024 for line in f if line.startswith(key))

    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # reset the peak-RSS mark to the current RSS
    before = status_mb("VmRSS:")
    t0 = time.perf_counter()
    try:
        load_yaml(sys.argv[1])
        message = None
    except SpecError as exc:
        message = str(exc)
    secs = time.perf_counter() - t0
    peak = status_mb("VmHWM:")
    print(json.dumps({"message": message, "secs": secs, "rss_mb": peak, "delta_mb": peak - before}))
""")


def _hostile(tmp: Path) -> dict[str, tuple[Path, str]]:
    """name → (file, expected message fragment)."""
    texts = {
        "billion_laughs": (billion_laughs(), "nodes with aliases expanded"),
        "bomb_9^7": (bomb(9, 7), "nodes with aliases expanded"),
        "101_aliases": ("a: &a x\nb: [" + ", ".join(["*a"] * 101) + "]\n", "more than 100 aliases"),
        "deep_100k_flow": ("[" * 100_000 + "]" * 100_000, "nesting deeper than 50 levels"),
        "deep_100k_lines": ("[\n" * 100_000 + "]" * 100_000, "nesting deeper than 50 levels"),
        "deep_100k_maps": ("{a: " * 100_000 + "}" * 100_000, "nesting deeper than 50 levels"),
        "nodes_1MB": ("[" + "0," * (MAX_BYTES // 2 - 2) + "0]", f"more than {MAX_NODES} nodes"),
        "huge_int": ("seed: " + "9" * (MAX_BYTES - 10) + "\n", "more than 4300 digits"),
        "python_tag": ("a: !!python/object/apply:os.system [echo pwned]\n", "unsupported tag"),
        "complex_key": ("? [a, b]\n: 1\n", "(complex key)"),
        "dup_key": ("a: 1\na: 2\n", "duplicate key 'a'"),
    }
    out = {}
    for name, (text, expect) in texts.items():
        p = tmp / f"{name}.yaml"
        p.write_text(text)
        out[name] = (p, expect)
    sparse = tmp / "sparse_50MB.yaml"
    with sparse.open("wb") as f:
        f.truncate(50 * 2**20)  # a hole: instant to make, reads as NULs
    real = tmp / "real_5MB.yaml"
    real.write_bytes(b"a: [" + b"1, " * (5 * 2**20 // 3) + b"1]\n")
    bad_utf8 = tmp / "bad_utf8.yaml"
    bad_utf8.write_bytes(b"a: ok\nb: \xff\xfe\n")
    out |= {"sparse_50MB": (sparse, "larger than 1 MB"), "real_5MB": (real, "larger than 1 MB"),
            "dev_zero": (Path("/dev/zero"), "larger than 1 MB"), "bad_utf8": (bad_utf8, "not UTF-8 text")}
    return out


HOSTILE_NAMES = ["billion_laughs", "bomb_9^7", "101_aliases", "deep_100k_flow", "deep_100k_lines",
                 "deep_100k_maps", "nodes_1MB", "huge_int", "python_tag", "complex_key", "dup_key",
                 "sparse_50MB", "real_5MB", "dev_zero", "bad_utf8"]


@pytest.fixture(scope="module")
def hostile_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, str]]:
    files = _hostile(tmp_path_factory.mktemp("hostile"))
    assert sorted(files) == sorted(HOSTILE_NAMES)
    return files


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_hostile_input_fails_within_1_s_and_100_MB(name: str, hostile_files: dict[str, tuple[Path, str]]) -> None:
    path, expect = hostile_files[name]
    run = subprocess.run([sys.executable, "-c", _RUNNER, str(path), str(MAIN)], capture_output=True,
                         text=True, timeout=20, check=True)
    result = json.loads(run.stdout)
    print(f"{name}: {result['secs'] * 1000:.2f} ms, peak RSS {result['rss_mb']:.1f} MB "
          f"(+{result['delta_mb']:.1f} MB while loading): {result['message']}")
    assert result["message"] is not None and expect in result["message"], result
    assert "\n" not in result["message"]
    assert result["secs"] < 1.0 and result["rss_mb"] < 100, result


# ---------------------------------------------------------------------------------------------
# Fuzz: whatever the text, the result is a plain document or one SpecError

_ALPHABET = st.sampled_from(list("[]{}:,-?&*!|>'\"#%@` \n\t\\~.0123456789eEaxyz") + ["<<", "!!", "---", "..."])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_ALPHABET, max_size=40), st.integers(0, 2400))
def test_fuzz_only_spec_errors(pieces: list[str], at: int) -> None:
    task = TASK.read_text()
    text = task[:at] + "".join(pieces) + task[at:]
    try:
        doc = load(text)
    except SpecError as exc:
        checked(exc, "t.yaml")
        return
    json.dumps(doc, allow_nan=True)  # plain values only
