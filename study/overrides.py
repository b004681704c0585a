"""Protocol overrides: ``--set apparatus.learner.eps=0.1`` applied to a protocol and validated as one.

A key is a dotted path into the protocol file's data: mapping keys by name, list items by
0-based position or, for lists of named items (``conditions``), by name, e.g.
``conditions.Fixed.settings.height_m``. A value is read as a YAML scalar or flow
collection with the protocol file's own rules (:class:`study.located.StrictLoader`):
``0.1`` a number, ``true`` a boolean, ``random`` a string, ``[1, 2]`` a list.

:func:`variant` returns the overridden protocol fully validated (schema, condition
settings, instruments, input files), its problems one line each and naming the override
that caused them rather than a line of a file nobody wrote.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from study.errors import ProtocolError
from study.loading import LoadedProtocol, load_protocol_text
from study.located import StrictLoader


class OverrideError(ProtocolError):
    """A ``--set`` or ``--range`` that does not parse or does not give a valid protocol (one line per problem)."""


@dataclass(frozen=True)
class Override:
    """One protocol value replaced: ``key`` (dotted path) and its new ``value``."""

    key: str
    value: Any

    def __str__(self) -> str:
        return f"{self.key}={_shown(self.value)}"


def _shown(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, width=10_000).strip().removesuffix("...").strip()


def protocol_data(loaded: LoadedProtocol) -> dict[str, Any]:
    """The protocol file's data as parsed (a fresh copy the caller may change)."""
    data = yaml.load(loaded.text, Loader=StrictLoader)
    if not isinstance(data, dict):
        raise OverrideError([f"{loaded.path}: the protocol is not a mapping"])
    return data


def _split_values(text: str) -> list[str]:
    """``a,b,[1, 2]`` -> ``["a", "b", "[1, 2]"]``: commas inside brackets or braces do not split."""
    parts, depth, current = [], 0, ""
    for ch in text:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    parts.append(current)
    return parts


def parse_value(text: str) -> Any:
    """A value as the protocol file would read it (see the module docstring)."""
    try:
        return yaml.load(text.strip(), Loader=StrictLoader)
    except yaml.YAMLError:
        return text.strip()


def _key(text: str, option: str) -> str:
    key = text.strip()
    if not re.fullmatch(r"[A-Za-z0-9_+-]+(\.[A-Za-z0-9_ +-]+)*", key):
        raise OverrideError([f"{option} {text}: {key!r} is not a dotted key such as apparatus.learner.eps"])
    return key


def parse_set(text: str) -> tuple[str, list[Any]]:
    """``key=v1,v2,...`` -> (key, values)."""
    key, sep, values = text.partition("=")
    if not sep or not values.strip():
        raise OverrideError([f"--set {text}: expected KEY=VALUE[,VALUE...], e.g. apparatus.learner.eps=0.1,0.2"])
    return _key(key, "--set"), [parse_value(v) for v in _split_values(values)]


def parse_single_sets(texts: Sequence[str], command: str) -> tuple[Override, ...]:
    """Each ``key=value`` of a command that takes one value per key (``power``, ``learners compare``)."""
    found = []
    for text in texts:
        key, parsed = parse_set(text)
        if len(parsed) != 1:
            raise OverrideError([f"--set {text}: {command} takes one value per key (a sweep takes several)"])
        found.append(Override(key, parsed[0]))
    return tuple(found)


def parse_range(text: str) -> tuple[str, float, float]:
    """``key=lo:hi`` -> (key, lo, hi) with lo < hi."""
    key, sep, bounds = text.partition("=")
    lo, colon, hi = bounds.partition(":")
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        low = high = float("nan")
    if not sep or not colon or not low < high:
        raise OverrideError([f"--range {text}: expected KEY=LOW:HIGH with LOW < HIGH, e.g. apparatus.learner.eps=0.05:0.5"])
    return _key(key, "--range"), low, high


def lookup(data: Any, key: str) -> Any:
    """The value at ``key`` in protocol data (None if absent)."""
    node = data
    for part in key.split("."):
        node = _child(node, part)
        if node is None:
            return None
    return node


def _child(node: Any, part: str) -> Any:
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list):
        index = _list_index(node, part)
        return node[index] if index is not None else None
    return None


def _list_index(node: list, part: str) -> int | None:
    if re.fullmatch(r"[0-9]+", part):
        return int(part) if int(part) < len(node) else None
    named = [i for i, item in enumerate(node) if isinstance(item, dict) and item.get("name") == part]
    return named[0] if named else None


def apply(data: dict[str, Any], overrides: Sequence[Override]) -> dict[str, Any]:
    """A copy of ``data`` with every override set (missing mappings on the way are created).

    Raises:
        OverrideError: a key runs through a value that is not a mapping or a list, or names
            a list item that does not exist (one line per such override).
    """
    out = copy.deepcopy(data)
    problems = []
    for override in overrides:
        parts = override.key.split(".")
        node: Any = out
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(node, list):
                index = _list_index(node, part)
                if index is None:
                    names = [str(item.get("name")) for item in node if isinstance(item, dict) and "name" in item]
                    known = f"names: {', '.join(names)}" if names else f"{len(node)} items"
                    problems.append(f"--set {override}: {'.'.join(parts[:depth]) or 'the protocol'} has no item {part!r} ({known})")
                    break
                if last:
                    node[index] = copy.deepcopy(override.value)
                else:
                    node = node[index]
            elif isinstance(node, dict):
                if last:
                    node[part] = copy.deepcopy(override.value)
                else:
                    node = node.setdefault(part, {})
            else:
                problems.append(f"--set {override}: {'.'.join(parts[:depth])} is {_shown(node)}, not a mapping or list")
                break
    if problems:
        raise OverrideError(problems)
    return out


def _without_location(line: str, path: str) -> str:
    """``path:12: field: message`` -> ``field: message`` (the lines of a generated file mean nothing to a reader)."""
    if line.startswith(f"{path}:"):
        rest = line[len(path) + 1 :]
        return re.sub(r"^[0-9]+: ", "", rest).lstrip()
    return line


def variant(loaded: LoadedProtocol, overrides: Sequence[Override], *, label: str | None = None) -> LoadedProtocol:
    """``loaded`` with ``overrides`` applied, validated as a protocol file read from the same folder.

    Args:
        label: how problems name the variant (default: its overrides, ``--set a=1 --set b=2``).

    Raises:
        OverrideError: one line per problem, each starting with ``label``.
    """
    if not overrides:
        return loaded
    data = apply(protocol_data(loaded), overrides)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10_000)
    shown = label or " ".join(f"--set {o}" for o in overrides)
    try:
        return load_protocol_text(text, loaded.path)
    except ProtocolError as exc:
        raise OverrideError([f"{shown}: {_without_location(line, str(loaded.path))}" for line in exc.problems]) from None
