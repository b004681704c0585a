"""Load a protocol file (YAML or JSON), validate it, and report problems one line each.

Every problem names the file, the line (YAML and JSON both, from the parser's marks)
and the field path, e.g.::

    protocols/x.yaml:14: participants.height_m.mean: mean 172.0 is outside 0.5..2.5 m (is the unit right?)

:func:`load_protocol` raises :class:`study.errors.ProtocolError` holding every problem.
Warnings (a design that cannot balance the given number of participants) do not stop
loading; they are returned beside the protocol.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from study.counterbalance import balance_warning
from study.errors import ProtocolError
from study.instruments.files import available_instruments
from study.protocol import StudyProtocol


@dataclass(frozen=True)
class LoadedProtocol:
    """A validated protocol with the exact text it came from."""

    protocol: StudyProtocol
    path: Path
    text: str
    sha256: str
    warnings: tuple[str, ...]


class _LineMap:
    """Field path -> 1-based line, from a composed YAML node tree."""

    def __init__(self, root: yaml.Node | None):
        self.root = root

    def locate(self, loc: tuple[Any, ...]) -> tuple[str, int | None]:
        node = self.root
        shown: list[str] = []
        line = node.start_mark.line + 1 if node is not None else None
        for i, part in enumerate(loc):
            child = self._child(node, part)
            if child is not None:
                node = child
                line = node.start_mark.line + 1
                shown.append(str(part))
            elif self._is_union_tag(node, part):
                continue  # pydantic inserts the discriminator's value; it is not part of the data path
            elif i == len(loc) - 1 or not isinstance(part, str) or node is None:
                shown.append(str(part))
        return ".".join(shown), line

    @staticmethod
    def _is_union_tag(node: yaml.Node | None, part: Any) -> bool:
        kind = _LineMap._child(node, "kind")
        return isinstance(kind, yaml.ScalarNode) and kind.value == str(part)

    @staticmethod
    def _child(node: yaml.Node | None, part: Any) -> yaml.Node | None:
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                if key.value == str(part):
                    return value
        if isinstance(node, yaml.SequenceNode) and isinstance(part, int) and 0 <= part < len(node.value):
            return node.value[part]
        return None

    def duplicate_keys(self) -> list[tuple[str, int]]:
        found: list[tuple[str, int]] = []

        def walk(node: yaml.Node, path: list[str]) -> None:
            if isinstance(node, yaml.MappingNode):
                seen: set[str] = set()
                for key, value in node.value:
                    if key.value in seen:
                        found.append((".".join(path + [key.value]), key.start_mark.line + 1))
                    seen.add(key.value)
                    walk(value, path + [key.value])
            elif isinstance(node, yaml.SequenceNode):
                for i, value in enumerate(node.value):
                    walk(value, path + [str(i)])

        if self.root is not None:
            walk(self.root, [])
        return found


def _message(error: dict[str, Any]) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown field"
    if kind == "missing":
        return "required field is missing"
    msg = error["msg"]
    return msg[len("Value error, "):] if msg.startswith("Value error, ") else msg


def _prefix(path: Path, line: int | None) -> str:
    return f"{path}:{line}" if line is not None else f"{path}"


def parse_text(text: str, path: Path) -> tuple[Any, _LineMap]:
    """Parse YAML or JSON (by suffix) into plain data plus a line map."""
    try:
        node = yaml.compose(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ProtocolError([f"{_prefix(path, line)}: not valid {'JSON' if path.suffix == '.json' else 'YAML'}: {problem}"]) from None
    lines = _LineMap(node)
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        line = getattr(exc, "lineno", None)
        raise ProtocolError([f"{_prefix(path, line)}: not valid JSON: {getattr(exc, 'msg', exc)}"]) from None
    return data, lines


def check_protocol(protocol: StudyProtocol, base_dir: Path) -> tuple[list[tuple[tuple[Any, ...], str]], list[tuple[tuple[Any, ...], str]]]:
    """Checks beyond the schema: condition settings, names, instruments, balance.

    Returns:
        (errors, warnings): lists of (field path, message).
    """
    errors: list[tuple[tuple[Any, ...], str]] = []
    warnings: list[tuple[tuple[Any, ...], str]] = []
    seen: dict[str, int] = {}
    settings_model = type(protocol.apparatus).condition_settings
    for i, cond in enumerate(protocol.conditions):
        if cond.name in seen:
            errors.append((("conditions", i, "name"), f"duplicate condition name {cond.name!r} (also conditions.{seen[cond.name]})"))
        seen.setdefault(cond.name, i)
        try:
            settings_model.model_validate(cond.settings)
        except ValidationError as exc:
            for err in exc.errors():
                errors.append((("conditions", i, "settings", *err["loc"]), _message(err)))
    known = available_instruments(base_dir, protocol.instruments.files)
    for i, name in enumerate(protocol.instruments.files):
        if not (base_dir / name).is_file():
            errors.append((("instruments", "files", i), f"instrument file {name!r} does not exist"))
    for i, inst in enumerate(protocol.instruments.after_each_condition):
        if inst not in known:
            errors.append((("instruments", "after_each_condition", i), f"unknown instrument {inst!r} (known: {', '.join(sorted(known)) or 'none'})"))
    named = [i for i in protocol.instruments.after_each_condition if i in known]
    if named:
        from study.instruments.library import load_instruments

        try:
            load_instruments(base_dir, protocol.instruments.files, named)
        except ProtocolError as exc:  # a broken instrument file: its own file:line: field messages
            errors.extend((("instruments", "after_each_condition"), f"instrument file problem: {line}") for line in exc.problems)
    names = set(protocol.condition_names())
    given = set(protocol.instruments.after_each_condition)
    for i, spec in enumerate(protocol.analyses):
        reference = getattr(spec, "reference", None)
        if reference is not None and reference not in names:
            errors.append((("analyses", i, "reference"), f"unknown condition {reference!r} (conditions: {', '.join(protocol.condition_names())})"))
        instrument = getattr(spec, "instrument", None)
        if instrument is not None and instrument not in given:
            errors.append((("analyses", i, "instrument"), f"instrument {instrument!r} is not given after each condition"))
        if getattr(spec, "test", None) == "paired_vs_reference" and reference is None:
            errors.append((("analyses", i, "reference"), "paired_vs_reference needs a reference condition"))
    warning = balance_warning(protocol.design.counterbalancing, len(protocol.conditions), protocol.participants.count)
    if warning:
        warnings.append((("design", "counterbalancing"), warning))
    return errors, warnings


def load_protocol(path: str | Path) -> LoadedProtocol:
    """Read, parse and validate a protocol file.

    Raises:
        ProtocolError: with one line per problem.
    """
    path = Path(path)
    return load_protocol_text(read_text(path, ProtocolError), path)


def read_text(path: Path, error: type[ProtocolError], missing: str = "no such file") -> str:
    """The UTF-8 text of ``path``; a missing or unreadable file raises ``error`` with one line."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error([f"{path}: {missing}"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error([f"{path}: cannot read: {exc}"]) from None


def load_protocol_text(text: str, path: Path) -> LoadedProtocol:
    """Validate protocol ``text`` as if read from ``path`` (used for stored protocols too)."""
    data, lines = parse_text(text, path)
    problems = [f"{_prefix(path, line)}: {key}: duplicate key" for key, line in lines.duplicate_keys()]
    if not isinstance(data, dict):
        raise ProtocolError(problems + [f"{_prefix(path, 1)}: the file must hold a mapping of protocol fields"])
    try:
        protocol = StudyProtocol.model_validate(data)
    except ValidationError as exc:
        for err in exc.errors():
            field, line = lines.locate(tuple(err["loc"]))
            problems.append(f"{_prefix(path, line)}: {field}: {_message(err)}")
        raise ProtocolError(problems) from None
    errors, warnings = check_protocol(protocol, path.parent)
    for loc, msg in errors:
        field, line = lines.locate(loc)
        problems.append(f"{_prefix(path, line)}: {field}: {msg}")
    if problems:
        raise ProtocolError(problems)
    shown = []
    for loc, msg in warnings:
        field, line = lines.locate(loc)
        shown.append(f"{_prefix(path, line)}: {field}: warning: {msg}")
    return LoadedProtocol(protocol, path, text, hashlib.sha256(text.encode("utf-8")).hexdigest(), tuple(shown))
