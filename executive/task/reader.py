"""Bounded, strict YAML 1.2 reading for task files: bytes → one plain document, or one SpecError.

libyaml (PyYAML's ``CParser``; the pure-Python parser without it) only yields *events*; they
are composed here in a loop with an explicit stack, so limits are checked before anything is
built and nothing recurses. Aliases are counted, never expanded (an alias yields the anchored
object, shared as in PyYAML); the node limit counts them expanded, which also bounds a later
``json.dumps``. Keys must resolve to ``str``: no complex, null, bool or number keys, no
duplicates, no ``<<`` merges. Scalars follow the YAML 1.2 core schema (see ``_BOOL`` …
``_FLOAT``); timestamps, ``1:20``, ``1_000`` stay strings; ``1e999`` is ``inf`` (finiteness is
the validator's business). Tags: only ``!!str !!int !!float !!bool !!null !!seq !!map``, on
nodes that fit them. Every failure is one :class:`SpecError` with a one-line message,
``file: key.path: what is wrong, got X`` (``file: what is wrong`` when it is file-level).
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from executive.errors import SpecError

try:
    from yaml.cyaml import CParser as _Parser  # libyaml: ~30x faster than the pure parser
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    _Parser = yaml.SafeLoader  # type: ignore[assignment,misc]  # only its get_event() is used

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_ALIASES", "MAX_NODES", "load_yaml", "load_yaml_text", "format_loc"]

MAX_BYTES = 1_048_576  #: a task file is a few kB
MAX_DEPTH = 50  #: nested collections (the root mapping is level 1)
MAX_ALIASES = 100  #: alias nodes (``*name``) in the document
MAX_NODES = 20_000  #: nodes with aliases expanded (a 2 kB task file has ~150)
MAX_INT_DIGITS = 4300  #: Python's default limit for int() ↔ str conversion


_CORE = "tag:yaml.org,2002:"
_NULL = re.compile(r"~|null|Null|NULL|")  # and the empty plain scalar
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_INT = re.compile(r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+")  # 0777 is 777; 0o17, 0x1F as in the core schema
_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)")
_PLAIN = re.compile("|".join(f"(?P<{kind}>{rx})" for kind, rx in [  # which type a plain scalar has, in order
    ("null", _NULL.pattern), ("bool", "|".join(_BOOL)), ("int", _INT.pattern), ("float", _FLOAT.pattern)]))
_NO = object()  #: "does not fit this type" / "no pending key"


class _Bad(Exception):
    """A problem with the node being composed; becomes a SpecError at that node's path."""


def _short(value: Any) -> str:
    """The value as the message shows it: ``repr``, cut to one short line."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:37]}… ({len(str(value))} characters)"


def _at(mark: Any) -> str:
    return f"at line {mark.line + 1}, column {mark.column + 1}"


def format_loc(loc: tuple[Any, ...]) -> str:
    """A key path as the project writes it: ``a.b[2].c`` (empty or unprintable keys quoted, long ones cut)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if part.isprintable() and part and len(part) <= 64 else _short(part)
            out += ("." if out else "") + key
    return out


def _as(kind: str, text: str) -> Any:
    """``text`` read as the core schema's ``kind`` (null, bool, int or float), else ``_NO``."""
    if kind == "null":
        return None if _NULL.fullmatch(text) else _NO
    if kind == "bool":
        return _BOOL.get(text, _NO)
    if kind == "int":
        if not _INT.fullmatch(text):
            return _NO
        try:
            if len(text.lstrip("+-")) <= MAX_INT_DIGITS:
                return int(text[2:], 8 if text[1] == "o" else 16) if text[:2] in ("0o", "0x") else int(text)
        except ValueError:  # sys.set_int_max_str_digits() was set lower than ours
            pass
        raise _Bad(f"integer has more than {MAX_INT_DIGITS} digits, got {_short(text)}")
    if not _FLOAT.fullmatch(text):  # the float form also covers "1", so !!float 1 is 1.0
        return _NO
    low = text.lower()
    if low.endswith("inf"):
        return -math.inf if text[0] == "-" else math.inf
    return math.nan if low.endswith("nan") else float(text)


def _scalar(ev: yaml.ScalarEvent) -> Any:
    """A scalar event's value by the YAML 1.2 core schema, or by its explicit core tag."""
    if ev.tag is None:
        m = _PLAIN.fullmatch(ev.value) if ev.implicit[0] else None  # plain and untagged: its form decides
        return ev.value if m is None else _as(m.lastgroup or "", ev.value)
    kind = ev.tag.removeprefix(_CORE) if ev.tag.startswith(_CORE) else ""
    if kind == "str":
        return ev.value
    if kind not in ("null", "bool", "int", "float"):
        raise _Bad(f"unsupported tag {_at(ev.start_mark)}, got {ev.tag.replace(_CORE, '!!', 1)}")
    if (value := _as(kind, ev.value)) is _NO:
        raise _Bad(f"not a valid !!{kind} {_at(ev.start_mark)}, got {_short(ev.value)}")
    return value


@dataclass(slots=True)
class _Frame:
    """An open collection: its value, its key path, its anchor and (mappings) the pending key."""

    value: dict[str, Any] | list[Any]
    loc: tuple[Any, ...]
    anchor: str | None
    start: int  #: the node count before it
    key: Any = _NO  #: the key whose value comes next

    def child(self) -> tuple[Any, ...]:
        """The key path of the node that comes next in this collection."""
        if isinstance(self.value, list):
            return (*self.loc, len(self.value))
        return self.loc if self.key is _NO else (*self.loc, self.key)


class _Composer:
    """Turns a parser's event stream into one plain document, within the limits."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.stack: list[_Frame] = []
        self.anchors: dict[str, tuple[Any, int]] = {}  #: name → (value, node count expanded)
        self.nodes = 0
        self.aliases = 0
        self.root: Any = None

    def limit(self, message: str, mark: Any) -> SpecError:
        """A file-level error: a limit, or a second document."""
        return SpecError(self.source, "", f"{message} {_at(mark)}")

    def count(self, n: int, mark: Any) -> None:
        self.nodes += n
        if self.nodes > MAX_NODES:
            raise self.limit(f"more than {MAX_NODES} nodes with aliases expanded,", mark)

    def compose(self, parser: Any) -> Any:
        """Consume every event; returns the document (``None`` if there is none)."""
        documents = 0
        while not isinstance(ev := parser.get_event(), yaml.StreamEndEvent):
            try:
                if isinstance(ev, yaml.ScalarEvent):
                    self.node(ev)
                    self.add(_scalar(ev), ev, ev.anchor, 1)
                elif isinstance(ev, yaml.CollectionEndEvent):
                    frame = self.stack.pop()
                    self.add(frame.value, ev, frame.anchor, self.nodes - frame.start)
                elif isinstance(ev, yaml.CollectionStartEvent):
                    self.open(ev)
                elif isinstance(ev, yaml.AliasEvent):
                    self.alias(ev)
                elif isinstance(ev, yaml.DocumentStartEvent) and (documents := documents + 1) > 1:
                    raise self.limit("expected a single document, got a second one", ev.start_mark)
            except _Bad as exc:
                loc = self.stack[-1].child() if self.stack else ()  # where the node goes: no state changed
                raise SpecError(self.source, format_loc(loc), str(exc)) from None
        return self.root

    def alias(self, ev: yaml.AliasEvent) -> None:
        """An alias: counted, checked, and its anchored value (not a copy) added."""
        self.aliases += 1
        if self.aliases > MAX_ALIASES:
            raise self.limit(f"more than {MAX_ALIASES} aliases", ev.start_mark)
        if any(f.anchor == ev.anchor for f in self.stack):
            raise _Bad(f"recursive alias {_at(ev.start_mark)}, got *{ev.anchor}")
        if ev.anchor not in self.anchors:
            raise _Bad(f"undefined alias {_at(ev.start_mark)}, got *{ev.anchor}")
        value, size = self.anchors[ev.anchor]
        self.count(size, ev.start_mark)
        self.add(value, ev)

    def open(self, ev: yaml.CollectionStartEvent) -> None:
        is_map = isinstance(ev, yaml.MappingStartEvent)
        if self.stack and isinstance(self.stack[-1].value, dict) and self.stack[-1].key is _NO:
            kind = "mapping" if is_map else "sequence"
            raise _Bad(f"mapping key {_at(ev.start_mark)} must be a string, got a {kind} (complex key)")
        if len(self.stack) >= MAX_DEPTH:
            raise self.limit(f"nesting deeper than {MAX_DEPTH} levels", ev.start_mark)
        if ev.tag is not None and ev.tag != _CORE + ("map" if is_map else "seq"):
            raise _Bad(f"unsupported tag {_at(ev.start_mark)}, got {ev.tag.replace(_CORE, '!!', 1)}")
        self.node(ev)
        loc = self.stack[-1].child() if self.stack else ()
        self.stack.append(_Frame({} if is_map else [], loc, ev.anchor, self.nodes - 1))

    def node(self, ev: yaml.NodeEvent) -> None:
        """Count a new node; its anchor, if any, must be a new name (as in PyYAML's composer)."""
        self.count(1, ev.start_mark)
        name = ev.anchor
        if name is not None and (name in self.anchors or any(f.anchor == name for f in self.stack)):
            raise _Bad(f"anchor defined twice {_at(ev.start_mark)}, got &{name}")

    def add(self, value: Any, ev: yaml.Event, anchor: str | None = None, size: int = 0) -> None:
        """Put a finished node (``size`` nodes expanded) into the open collection, or the root."""
        if anchor is not None:
            self.anchors[anchor] = (value, size)
        if not self.stack:
            self.root = value
            return
        frame = self.stack[-1]
        if isinstance(frame.value, list):
            frame.value.append(value)
        elif frame.key is not _NO:
            frame.value[frame.key] = value
            frame.key = _NO
        elif not isinstance(value, str):
            got = "null" if value is None else f"{type(value).__name__} {_short(value)}"
            raise _Bad(f"mapping key {_at(ev.start_mark)} must be a string, got {got}")
        elif value == "<<" and isinstance(ev, yaml.ScalarEvent) and ev.implicit[0]:
            raise _Bad(f"merge keys are not supported {_at(ev.start_mark)}, got <<")
        elif value in frame.value:
            raise _Bad(f"duplicate key {_short(value)} {_at(ev.start_mark)}, got it a second time")
        else:
            frame.key = value


def _syntax_error(source: str, text: str, exc: yaml.YAMLError) -> SpecError:
    """A reader/scanner/parser error → ``file: not valid YAML: … at line L, column C``."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        problem = exc.problem or "syntax error"
        if "maximum nesting depth" in problem:  # libyaml's own limit (1000), hit while looking ahead
            return SpecError(source, "", f"nesting deeper than {MAX_DEPTH} levels {_at(exc.problem_mark)}")
        return SpecError(source, "", f"not valid YAML: {problem} {_at(exc.problem_mark)}")
    if isinstance(exc, yaml.reader.ReaderError):  # the first such character is the one reported
        before = text[: max(text.find(chr(exc.character)), 0)]
        line, column = before.count("\n") + 1, len(before) - before.rfind("\n")
        return SpecError(source, "", f"not valid YAML: {exc.reason} at line {line}, column {column}, "
                                     f"got character #x{exc.character:04x}")
    return SpecError(source, "", f"not valid YAML: {str(exc).splitlines()[0]}")


def load_yaml_text(text: str, source: str) -> Any:
    """Parse one YAML document from ``text`` strictly and within the limits.

    Raises:
        SpecError: not YAML, empty, over a limit, or a key, tag or scalar this loader refuses.
    """
    parser = None
    try:
        parser = _Parser(text)
        doc = _Composer(source).compose(parser)
    except yaml.YAMLError as exc:
        raise _syntax_error(source, text, exc) from None
    finally:
        if parser is not None:
            parser.dispose()
    if doc is None:
        raise SpecError(source, "", "the file is empty")
    return doc


def load_yaml(path: str | Path) -> tuple[Any, str]:
    """Read a task file strictly: ``(plain document, sha256 hex of the bytes)``.

    Reads at most ``MAX_BYTES + 1`` bytes, so a huge file or ``/dev/zero`` is cheap to refuse.

    Raises:
        SpecError: unreadable, too big, not UTF-8, or anything :func:`load_yaml_text` refuses.
    """
    source = str(path)
    try:
        with Path(path).open("rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise SpecError(source, "", f"cannot read the file ({exc.strerror or exc})") from None
    if len(raw) > MAX_BYTES:
        raise SpecError(source, "", f"the file is larger than 1 MB, got more than {MAX_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        bad = f"not UTF-8 text, got byte 0x{raw[exc.start]:02x} on line {line}"
        raise SpecError(source, "", bad) from None
    return load_yaml_text(text, source), hashlib.sha256(raw).hexdigest()
