"""Bounded YAML reading for files a user hands to the simulator (wing files).

A wing file is a few kilobytes of plain mappings, lists and scalars. What this reader accepts, and
why (docs/wing_files.md "Limits of a wing file"):

- at most `max_bytes` bytes (the file is read with a bounded read: a 50 MB list is refused before
  it is parsed);
- no anchors, aliases or merge keys (`&a`, `*a`, `<<`): an alias expands to a shared copy of a whole
  subtree, so a "billion laughs" file of a few hundred bytes would expand to gigabytes once walked;
- nesting at most `max_depth` collections deep (the composer recurses per level);
- integers of at most `MAX_INT_DIGITS` digits (a 5000-digit integer is not a physical value, and
  Python refuses to convert one);
- mapping keys must be strings.

Every refusal is a `YamlLimitError` (a ValueError) with one line: the file, the line number where
known, and what is wrong.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import yaml

__all__ = ["YamlLimitError", "load_bounded", "MAX_BYTES", "MAX_DEPTH", "MAX_INT_DIGITS"]

MAX_BYTES = 64 * 1024
MAX_DEPTH = 8
MAX_INT_DIGITS = 30
_INT_DIGITS = re.compile(r"[0-9a-fA-F]")


class YamlLimitError(ValueError):
    """A file is not accepted by the bounded reader (one line: where and why)."""


def _where(node_or_mark) -> str:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    line = getattr(mark, "line", None)
    return f" (line {line + 1})" if line is not None else ""


def _at(key: str, node_or_mark) -> str:
    """'key (line N)', or 'line N' when there is no key."""
    return (key + _where(node_or_mark)) if key else _where(node_or_mark).strip(" ()")


_BASE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml when present: 7x faster


def _check_events(text: str, max_depth: int) -> None:
    """One pass over the parser's events (no tree built): refuse aliases, anchors and nesting deeper
    than max_depth, naming the key path (e.g. flaps[0].limit_rad) and line."""
    frames: list[list] = []          # [is_mapping, expecting_key, current key or index]

    def path() -> str:
        parts = [(f"[{f[2]}]" if not f[0] else f".{f[2]}") for f in frames if f[2] is not None]
        return "".join(parts).lstrip(".")

    for event in yaml.parse(text, Loader=_BASE_LOADER):
        if isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            frames.pop()
            continue
        if not isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent, yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            continue
        top = frames[-1] if frames else None
        if top is not None and top[0]:
            if top[1] and isinstance(event, yaml.ScalarEvent):
                top[2] = event.value
            top[1] = not top[1]
        elif top is not None:
            top[2] = 0 if top[2] is None else top[2] + 1
        if isinstance(event, yaml.AliasEvent):
            raise YamlLimitError(f"{_at(path(), event)}: YAML aliases ('*{event.anchor}') are not accepted")
        if event.anchor is not None:
            raise YamlLimitError(f"{_at(path(), event)}: YAML anchors ('&{event.anchor}') are not accepted")
        if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            if len(frames) >= max_depth:
                raise YamlLimitError(f"{_at(path(), event)}: nested more than {max_depth} levels deep")
            frames.append([isinstance(event, yaml.MappingStartEvent), True, None])


class _Loader(_BASE_LOADER):
    """Safe loader whose constructor refuses merge keys, non-string keys and huge integers (aliases,
    anchors and depth are refused before, by `_check_events`)."""

    def construct_yaml_int(self, node):
        if len(_INT_DIGITS.findall(node.value)) > MAX_INT_DIGITS:
            raise YamlLimitError(f"{_at('', node)}: integer with more than {MAX_INT_DIGITS} digits")
        return super().construct_yaml_int(node)

    def construct_mapping(self, node, deep=False):
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise YamlLimitError(f"{_at('', key_node)}: YAML merge keys ('<<') are not accepted")
            if key_node.tag != "tag:yaml.org,2002:str":
                raise YamlLimitError(f"{_at(str(key_node.value), key_node)}: keys must be names such as "
                                     "semi_span_m, not a number or other value")
            if value_node.tag == "tag:yaml.org,2002:int" and len(_INT_DIGITS.findall(value_node.value)) > MAX_INT_DIGITS:
                raise YamlLimitError(f"{_at(str(key_node.value), value_node)}: integer with more than "
                                     f"{MAX_INT_DIGITS} digits")
        return super().construct_mapping(node, deep=deep)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def load_bounded(path: str | os.PathLike, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH):
    """Parse the YAML file at `path` within the limits above; YamlLimitError naming the file (and
    line) otherwise. OSError (missing, unreadable) passes through for the caller to word."""
    path = Path(path)
    with open(path, "rb") as handle:
        raw = handle.read(max_bytes + 1)
    if len(raw) > max_bytes:
        raise YamlLimitError(f"{path}: larger than {max_bytes} bytes (the limit for this kind of file)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlLimitError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        _check_events(text, max_depth)
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except YamlLimitError as exc:
        raise YamlLimitError(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise YamlLimitError(f"{path}{_where(mark) if mark else ''} is not valid YAML: {problem}") from None
    except (ValueError, OverflowError, RecursionError) as exc:   # e.g. a malformed timestamp or number
        raise YamlLimitError(f"{path}: value not readable: {type(exc).__name__}: {str(exc).splitlines()[0]}") from None
