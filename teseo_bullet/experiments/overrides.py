"""``KEY=VALUE`` overrides of configuration dataclasses from the command line.

``--learner-set k_z=-1`` replaces one field of the learner's :class:`LearnerConfig`;
``--env-set reinforcement.step_cost=0.1`` one field of a nested part of the environment's
config. Values are read as JSON where they parse (``true``, ``null``, ``0.3``, ``"centre"``)
and as plain text otherwise (``growth_overlap=centre``); ``inf`` is infinity, as a saved
config writes it (``d_max=inf``). The dataclass's own validation then
checks the value, so a wrong one gives the same one-line error as a wrong config file.
The dataset's manifest records the whole resulting tree, so an overridden run replays.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
from collections.abc import Sequence
from typing import Any

from teseo_bullet.errors import ConfigError


def parse_value(text: str) -> Any:
    """JSON if ``text`` parses as JSON, ``inf`` as infinity, else the text itself."""
    if text in ("inf", "+inf"):
        return math.inf
    try:
        return json.loads(text)
    except ValueError:
        return text


def _replace(obj: Any, path: list[str], value: Any, option: str, item: str) -> Any:
    names = [f.name for f in dataclasses.fields(obj)]
    key = path[0]
    if key not in names:
        close = difflib.get_close_matches(key, names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"{option} {item}: {type(obj).__name__} has no field {key!r}{hint}")
    current = getattr(obj, key)
    if len(path) > 1:
        if not (dataclasses.is_dataclass(current) and not isinstance(current, type)):
            raise ConfigError(f"{option} {item}: {type(obj).__name__}.{key} has no fields to set")
        value = _replace(current, path[1:], value, option, item)
    elif dataclasses.is_dataclass(current) and not isinstance(current, type):
        raise ConfigError(f"{option} {item}: {type(obj).__name__}.{key} is a group; name one of its fields "
                          f"({key}.{dataclasses.fields(current)[0].name}=...)")
    try:
        return dataclasses.replace(obj, **{key: value})
    except ConfigError as exc:
        raise ConfigError(f"{option} {item}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{option} {item}: {exc}") from None


def apply(obj: Any, items: Sequence[str] | None, option: str) -> Any:
    """``obj`` (a frozen dataclass) with every ``KEY=VALUE`` of ``items`` applied, in order."""
    for item in items or ():
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option}: expected KEY=VALUE, got {item!r}")
        obj = _replace(obj, key.strip().split("."), parse_value(text.strip()), option, item)
    return obj
