"""Dataclasses from nested mappings (as YAML gives) and back: one loader, one serializer.

:func:`from_mapping` builds any of the package's config dataclasses
(``GreeParams``, ``Scenario`` and their parts) from nested dicts, field by
field from the type hints: a field with a validation rule in its metadata
(``{"rule": ...}``) is checked by :func:`gree_drake.validation.check_value`,
nested dataclasses and ``list[...]`` fields recursively. Unknown keys and
wrongly typed values raise ``ValueError`` naming the dotted field.
:func:`to_plain` is the inverse.
"""
from __future__ import annotations

import dataclasses
import functools
import typing

import yaml

from .validation import REAL, check_value


def yaml_number(value):
    """YAML 1.1 reads ``1e-9`` (no dot) as a string; take it as the number.

    Only strings that are plain decimal literals are converted, so ``abc``,
    ``nan`` or ``inf`` spelled out still fail validation.

    Parameters
    ----------
    value : object
        What YAML read.
    """
    if isinstance(value, str):
        text = value.strip()
        if text and all(ch in "0123456789+-.eE" for ch in text):
            try:
                return float(text)
            except ValueError:
                pass
    return value


#: The deepest nesting a YAML input may have (a scenario has four levels).
MAX_YAML_DEPTH = 32
#: The most values (YAML nodes) an input may hold: a scenario has about 150,
#: and parsing costs about 45 us a node (20,000: under a second).
MAX_YAML_NODES = 20_000


class _DuplicateKeyCheck(yaml.SafeLoader):
    """A YAML loader that refuses what a config never needs and a parser
    would take silently or at length: a key given twice in one mapping (YAML
    parsers keep the last one), a key that is not a name or starts with ``_``,
    an explicit tag (``!!float``, ``!!python/...``), an alias (``*a``:
    expanded, a few of them make a document of gigabytes), nesting past
    :data:`MAX_YAML_DEPTH` and more than :data:`MAX_YAML_NODES` values."""

    _depth = 0
    _nodes = 0

    def compose_node(self, parent, index):
        self._nodes += 1
        if self._nodes > MAX_YAML_NODES:
            line = self.peek_event().start_mark.line + 1
            raise ValueError(f"line {line}: more than {MAX_YAML_NODES} values (a scenario "
                             "or spec has a few hundred; a long series belongs in a "
                             "record file)")
        if self.check_event(yaml.AliasEvent):
            line = self.peek_event().start_mark.line + 1
            raise ValueError(f"line {line}: a YAML alias (*name); aliases are not read "
                             "here: write the value out")
        event = self.peek_event()
        if getattr(event, "tag", None) is not None:
            tag = event.tag.replace("tag:yaml.org,2002:", "!!")
            raise ValueError(f"line {event.start_mark.line + 1}: a YAML tag ({tag}); "
                             "tags are not read here: write the plain value")
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                line = self.peek_event().start_mark.line + 1
                raise ValueError(f"line {line}: nested deeper than {MAX_YAML_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        first = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            line = key_node.start_mark.line + 1
            if not isinstance(key, str):
                raise ValueError(f"line {line}: the key {key!r} is not a name (keys are "
                                 "field names)")
            if key.startswith("_"):
                raise ValueError(f"line {line}: the key {key!r} starts with '_', as no field "
                                 "does (a comment is '# ...')")
            if key in first:
                raise ValueError(f"{key}: given twice (lines {first[key]} and {line})")
            first[key] = line
        return super().construct_mapping(node, deep)


def load_yaml_mapping(text: str, where: str) -> dict:
    """The YAML document ``text`` as a dict ({} when empty); ``where`` names
    it in the error for malformed YAML, a key given twice, or a document that
    is not a mapping.

    Parameters
    ----------
    text : str
        YAML.
    where : str
        What the errors name (a file, an option).
    """
    from pydrake.common.yaml import yaml_load

    try:
        yaml.load(text, Loader=_DuplicateKeyCheck)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    except yaml.YAMLError as e:           # malformed, or a tag (!!python/...): one line
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ValueError(f"{where}: not valid YAML{at}: {problem}") from None
    except RecursionError:
        raise ValueError(f"{where}: nested too deeply") from None
    try:
        data = yaml_load(data=text) if text.strip() else {}
    except Exception as e:  # malformed YAML
        raise ValueError(f"{where}: not valid YAML: {e}") from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a mapping of keys to values "
                         f"(got {type(data).__name__})")
    return data


def to_yaml(plain) -> str:
    """``plain`` (a dataclass, or what :func:`to_plain` gives) as YAML text: the one
    YAML writer of the package (parameters, scenarios).

    Parameters
    ----------
    plain : object
        A dataclass, or nested dicts and lists of plain values.
    """
    from pydrake.common.yaml import yaml_dump

    return yaml_dump(to_plain(plain))


def to_plain(obj):
    """Dataclasses as nested dicts and lists of plain values (YAML-ready).

    Parameters
    ----------
    obj : object
        A dataclass, list, dict or plain value.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.asdict(obj)
    if isinstance(obj, list):
        return [to_plain(v) for v in obj]
    return obj


def from_mapping(cls, data, prefix: str = ""):
    """An instance of dataclass ``cls`` from the mapping ``data``; keys left
    out keep their defaults. ``prefix`` is the dotted path of ``data``.

    Parameters
    ----------
    cls : type
        A dataclass.
    data : dict
        Its fields by name.
    prefix : str
        The dotted path of ``data``, for the errors.
    """
    where = prefix.rstrip(".") or cls.__name__
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a mapping of keys to values "
                         f"(got {type(data).__name__})")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields), key=str)
    if unknown:
        raise ValueError(f"{prefix}{unknown[0]}: unknown key (allowed at "
                         f"{prefix.rstrip('.') or 'top level'}: {', '.join(fields)})")
    hints = _type_hints(cls)
    kwargs = {name: _field_value(fields[name], hints[name], value, prefix + name)
              for name, value in data.items()}
    try:
        return cls(**kwargs)       # cross-field rules run here, without the path
    except ValueError as e:
        raise ValueError(f"{prefix}{e}") from None


@functools.lru_cache(maxsize=None)
def _type_hints(cls) -> dict:
    """``typing.get_type_hints(cls)``, once a class (it parses the
    annotations' strings each call: half a sweep's draw check)."""
    return typing.get_type_hints(cls)


def _field_value(f, hint, value, path):
    if "rule" in f.metadata:
        return check_value(path, yaml_number(value), f.metadata["rule"])
    if dataclasses.is_dataclass(hint):
        return from_mapping(hint, value, path + ".")
    if typing.get_origin(hint) is list:
        if not isinstance(value, list):
            raise ValueError(f"{path}: must be a list (got {value!r})")
        (item,) = typing.get_args(hint) or (object,)
        return [_item_value(item, v, f"{path}[{i}]") for i, v in enumerate(value)]
    return _scalar_value(hint, value, path)


def _item_value(item, value, path):
    if dataclasses.is_dataclass(item):
        return from_mapping(item, value, path + ".")
    if item is str:
        return str(value)
    return _scalar_value(item, value, path)


def _scalar_value(hint, value, path):
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{path}: must be text (got {value!r})")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{path}: must be true or false (got {value!r})")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{path}: must be a whole number (got {value!r})")
        return value
    return check_value(path, yaml_number(value), REAL)
