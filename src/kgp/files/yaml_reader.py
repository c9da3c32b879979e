"""The one YAML reader of kgp: PyYAML's safe loader with the doors that hostile files use shut.

Every YAML kgp reads (workspace files, the ``/workspaces/*/yaml`` attribute of an
oracle dataset) goes through :func:`load_yaml`. On top of ``yaml.SafeLoader``
(no Python objects) it refuses, before any value is converted:

- anchors and aliases (``&a`` / ``*a``): nested aliases expand exponentially
  (a 314-byte "billion laughs" file grew past 3 GB), and kgp never writes them;
- merge keys (``<<:``), which exist to combine aliases;
- a key given twice in one mapping: YAML keeps the last one, which silently drops
  the first (a second ``obstacles:`` list deletes the first one's walls);
- integers of more than :data:`MAX_INT_DIGITS` digits (a workspace needs none, and
  Python refuses to convert very long ones back to text);
- nesting deeper than :data:`MAX_DEPTH` (the composer recurses once per level);
- texts longer than :data:`MAX_YAML_BYTES` and documents of more than :data:`MAX_NODES` nodes.

Anchors, aliases, depth and the node count are checked on the parser's event
stream (libyaml's C parser where PyYAML has it: 10,000 boxes take 0.5 s there
against 16 s in pure Python) before anything is composed or constructed.
"""

from __future__ import annotations

import os
from typing import Any

import yaml

from kgp.errors import InputError
from kgp.files.reading import read_bounded_text

#: Longest YAML text read [characters]; a workspace of 256 boxes with long names and
#: full-precision numbers takes about 80,000, the shipped ones about 1,000.
MAX_YAML_BYTES = 200_000
#: Most YAML nodes (scalars, lists, mappings) in one document; a box is about 13.
MAX_NODES = 20_000
#: Deepest nesting of lists and mappings; a workspace needs 4.
MAX_DEPTH = 32
#: Longest integer literal [digits, sign included]; int64 has 19.
MAX_INT_DIGITS = 20


class _Refused(yaml.MarkedYAMLError):
    """A construct kgp does not read; carries the position like PyYAML's own errors."""


_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _check_events(text: str) -> None:
    """Refuse anchors, aliases, deep nesting and too many nodes, from the event stream alone."""
    depth = nodes = 0
    for event in yaml.parse(text, Loader=_BASE):
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise _Refused(None, None, "anchors and aliases (& and *) are not allowed in kgp files", event.start_mark)
        if isinstance(event, (yaml.ScalarEvent, yaml.CollectionStartEvent)):
            nodes += 1
            if nodes > MAX_NODES:
                raise _Refused(None, None, f"more than {MAX_NODES} values", event.start_mark)
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise _Refused(None, None, f"nesting deeper than {MAX_DEPTH} levels", event.start_mark)
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


class StrictLoader(_BASE):
    """PyYAML's safe loader (libyaml's where available) refusing merge keys and duplicate keys.

    Use it through :func:`load_yaml`, which first refuses anchors, aliases, deep
    nesting and large documents on the event stream.
    """

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: set = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise _Refused(None, None, "merge keys (<<) are not allowed in kgp files", key_node.start_mark)
                if isinstance(key_node, yaml.ScalarNode):
                    key = self.construct_object(key_node, deep=True)
                    if key in seen:
                        shown = str(key)[:40]
                        raise _Refused(None, None, f"key {shown!r} is given twice; each key may appear once", key_node.start_mark)
                    seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        text = str(node.value).replace("_", "")
        if len(text) > MAX_INT_DIGITS:
            raise _Refused(None, None, f"an integer of {len(text)} digits; at most {MAX_INT_DIGITS} are read", node.start_mark)
        return super().construct_yaml_int(node)


StrictLoader.add_constructor("tag:yaml.org,2002:int", StrictLoader.construct_yaml_int)


class NoAliasDumper(yaml.SafeDumper):
    """Writes a value twice rather than as an alias, so that kgp's own files stay readable by :class:`StrictLoader`."""

    def ignore_aliases(self, data) -> bool:  # PyYAML's signature
        return True


def load_yaml(text: Any, source: str, error: type[InputError] = InputError) -> Any:
    """Parse ``text`` with :class:`StrictLoader`; ``error(f"{source}: ...")`` with one line for anything refused.

    Args:
        text: the YAML text (str; bytes are decoded as UTF-8).
        source: the file (or HDF5 attribute) named in errors.
        error: the :class:`InputError` subclass raised.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError:
            raise error(f"{source}: not UTF-8 text") from None
    if not isinstance(text, str):
        raise error(f"{source}: expected YAML text, got {type(text).__name__}")
    if len(text) > MAX_YAML_BYTES:
        raise error(f"{source}: {len(text)} characters; kgp reads YAML of at most {MAX_YAML_BYTES} characters")
    try:
        _check_events(text)
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - StrictLoader is a SafeLoader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None)
        reason = f": {problem}" if isinstance(exc, _Refused) and problem else ""
        raise error(f"{source}: not valid YAML{where}{reason}") from None
    except RecursionError:
        raise error(f"{source}: not valid YAML: nested too deeply") from None


def read_yaml_text(path: str | os.PathLike, what: str, error: type[InputError] = InputError) -> str:
    """The text of the YAML file ``path`` through kgp's bounded reader (:func:`kgp.files.reading.read_bounded_text`):
    a regular file of at most :data:`MAX_YAML_BYTES` bytes, else ``error`` with one line (``what`` names the
    kind of file: "workspace", "problem"); FIFOs, devices and directories are refused unread."""
    return read_bounded_text(path, MAX_YAML_BYTES, what, error)
