"""Configs from Python: a TOML file, a nested dict, or keyword overrides
named like the config keys (``abs_p_max_w=0.2`` is ``[abs] p_max_w``).
Everything becomes the CLI's ``section.key=value`` overrides, so the Rust
side checks every key and value with the same messages as ``skycell --set``.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import tomllib
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from . import _core

_DEFAULTS = tomllib.loads(_core.default_config_toml())
#: The config's sections (``[abs]``, ``[learning]``, ...).
SECTIONS = tuple(k for k, v in _DEFAULTS.items() if isinstance(v, dict))
#: Top-level keys (``seed``).
TOP_LEVEL = tuple(k for k, v in _DEFAULTS.items() if not isinstance(v, dict))


def toml_value(v: Any) -> str:
    """A TOML literal for a Python value (bool, int, float, str, list, dict,
    NumPy scalars and arrays)."""
    if hasattr(v, "tolist"):  # NumPy scalars and arrays
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} value {v!r} as TOML")


def _flatten(config: Mapping[str, Any]) -> list[str]:
    out = []
    for key, value in config.items():
        if isinstance(value, Mapping) and key in SECTIONS:
            for k, v in value.items():
                out.append(f"{key}.{k}={toml_value(v)}")
        else:
            out.append(f"{key}={toml_value(value)}")
    return out


def _keyword(name: str) -> str:
    if name in TOP_LEVEL:
        return name
    # Longest section first (none is a prefix of another today).
    for s in sorted(SECTIONS, key=len, reverse=True):
        if name.startswith(s + "_") and len(name) > len(s) + 1:
            return f"{s}.{name[len(s) + 1:]}"
    near = difflib.get_close_matches(name, _KEYWORDS, n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise TypeError(
        f"unknown keyword {name!r}: use <section>_<key> with a section of {list(SECTIONS)} "
        f"(e.g. abs_p_max_w=0.2) or one of {list(TOP_LEVEL)}{hint}"
    )


#: Every keyword an override can take: ``seed``, ``abs_p_max_w``, ...
_KEYWORDS = list(TOP_LEVEL) + [f"{s}_{k}" for s in SECTIONS for k in _DEFAULTS[s]]

T = TypeVar("T")


#: A config skycell refuses (a ``ValueError``), with ``key``, ``value``,
#: ``rule`` and, for an unknown name, ``suggestion``.
ConfigError = _core.ConfigError


def python_words(e: ConfigError, overrides: Mapping[str, Any]) -> ConfigError:
    """The Rust side's error about a bad override in the words of the
    keyword that made it: ``keyword `users_cuont=3``` for ``--set
    users.cuont=3``, its key that keyword and a suggested key a keyword too
    (from the error's fields, not its text). Other errors as they are."""
    for name, value in overrides.items():
        try:
            key = _keyword(name)
        except TypeError:
            continue
        if e.key != key or e.value != toml_value(value):
            continue
        rule = e.rule
        if e.suggestion is not None:
            shown, whole = e.suggestion
            rule = rule.replace(f"did you mean `{shown}`?", f"did you mean `{whole.replace('.', '_', 1)}`?")
        out = ConfigError(f"config override: keyword `{name}={value!r}`: {rule}")
        out.key, out.value, out.rule, out.suggestion = name, e.value, rule, e.suggestion
        return out
    return e


def with_python_words(overrides: Mapping[str, Any] | None, call: Callable[..., T], *args: Any) -> T:
    """``call(*args)``, its :class:`ConfigError` worded by :func:`python_words`."""
    try:
        return call(*args)
    except ConfigError as e:
        raise python_words(e, overrides or {}) from None


def resolve(config: Any = None, overrides: Mapping[str, Any] | None = None) -> tuple[str, list[str]]:
    """(TOML text, override list) for ``config`` (None: the paper's defaults;
    a path to a TOML file; or a nested dict) and keyword ``overrides``."""
    text = ""
    sets: list[str] = []
    if config is None:
        pass
    elif isinstance(config, (str, os.PathLike)):
        # The file with the files it `extends`, its file keys resolved.
        text = _core.config_file_toml(config)
    elif isinstance(config, Mapping):
        sets.extend(_flatten(config))
    else:
        raise TypeError(f"config must be None, a path or a dict, not {type(config).__name__}")
    for name, value in (overrides or {}).items():
        sets.append(f"{_keyword(name)}={toml_value(value)}")
    return text, sets
