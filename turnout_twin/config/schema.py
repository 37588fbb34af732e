"""Small generic validation helpers: one per kind of check, used by every loader.

A :class:`Node` is a value read from a YAML file together with where it sits
(file label and key path). The helpers return plain Python values or raise
:class:`ConfigError` with a message of the form
``config/turnouts/x.yaml: bearers[3].x_m: expected a number greater than 0, got -1``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import yaml

from .errors import ConfigError

_MISSING = object()


def describe(value: Any) -> str:
    """A short, readable rendering of an offending value for error messages."""
    if isinstance(value, bool):
        return f"{value!r} (a bool)"
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return repr(value)
        return f"{value!r} (a string)"
    if value is None:
        return "null"
    if isinstance(value, (dict, list)):
        text = repr(value)
        return f"a {type(value).__name__} {text[:60] + '...' if len(text) > 60 else text}"
    return repr(value)


@dataclass(frozen=True)
class Node:
    """A YAML value and its location: ``file`` label and dotted ``path``."""

    value: Any
    file: str
    path: str = ""

    def fail(self, expected: str, got: Any = _MISSING) -> ConfigError:
        """Build (not raise) the error ``<file>: <path>: expected <expected>, got <value>``."""
        tail = "" if got is _MISSING else f", got {describe(got)}"
        return self.error(f"expected {expected}{tail}")

    def error(self, text: str) -> ConfigError:
        """Build (not raise) the error ``<file>: <path>: <text>``."""
        where = f"{self.file}: {self.path}" if self.path else self.file
        return ConfigError(f"{where}: {text}", file=self.file, key=self.path)

    def child_path(self, key: str | int) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else str(key)

    def at(self, key: str | int, value: Any) -> "Node":
        return Node(value, self.file, self.child_path(key))


def load_yaml(path: Path, label: str) -> Node:
    """Read a YAML file with ``yaml.safe_load``.

    Raises:
        ConfigError: unreadable file or YAML syntax error (with line and column).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{label}: cannot read file: {exc.strerror or exc}", file=label) from exc
    try:
        # safe_load builds plain data only: a tag such as !!python/object/apply is an
        # error, never a call (configs come from users)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if isinstance(exc, yaml.constructor.ConstructorError):
            raise ConfigError(f"{label}: unsupported YAML tag at {where} ({problem}): configs are plain YAML, "
                              f"read with safe loading", file=label) from exc
        raise ConfigError(f"{label}: YAML syntax error at {where}: {problem}", file=label) from exc
    return Node(data, label, "")


def mapping(node: Node, required: Iterable[str], optional: Iterable[str] = ()) -> dict[str, Node]:
    """Check a mapping with exactly the allowed keys; return its children as Nodes.

    Missing optional keys are absent from the result (use :func:`opt`).

    Raises:
        ConfigError: not a mapping, a required key missing, or an unknown key.
    """
    required = tuple(required)
    allowed = required + tuple(k for k in optional if k not in required)
    if not isinstance(node.value, dict):
        raise node.fail(f"a mapping with keys {list(allowed)}", node.value)
    where = f"in {node.path}" if node.path else "at the top level"
    for key in node.value:
        if key not in allowed:
            raise node.at(str(key), None).error(
                f"unknown key '{key}' {where} (a typo?); expected one of the allowed keys: {', '.join(allowed)}")
    for key in required:
        if key not in node.value:
            raise node.at(key, None).error(f"missing required key '{key}' {where} "
                                           f"(expected a mapping with keys {', '.join(required)})")
    return {str(k): node.at(str(k), v) for k, v in node.value.items()}


def opt(children: Mapping[str, Node], key: str, default: Any, parent: Node) -> Node:
    """The child ``key`` or a Node holding ``default`` at that path."""
    return children[key] if key in children else parent.at(key, default)


def number(node: Node, *, gt: float | None = None, ge: float | None = None,
           le: float | None = None, integer: bool = False, what: str = "") -> float:
    """A finite real number (bools are not numbers) with optional bounds.

    ``what`` names the bound in words (``"bearers[2].x_m = 1.2"``) when it is not
    a plain constant.

    Raises:
        ConfigError: wrong type, NaN/inf, not an integer, or outside the bounds.
    """
    kind = "an integer" if integer else "a number"
    bounds = []
    if gt is not None:
        bounds.append(f"greater than {what or _fmt(gt)}")
    if ge is not None:
        bounds.append(f"at least {what or _fmt(ge)}")
    if le is not None:
        bounds.append(f"at most {_fmt(le)}")
    expected = kind + (" " + " and ".join(bounds) if bounds else "")
    v = node.value
    if isinstance(v, str) and _YAML11_EXP.match(v.strip()):
        raise node.fail(f"{expected} (YAML 1.1 reads {v} as a string: write the mantissa with a dot and "
                        f"the exponent with a sign, e.g. 1.0e+6)", v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise node.fail(expected, v)
    if not math.isfinite(v):
        raise node.fail(f"{expected} (finite)", v)
    if integer and float(v) != int(v):
        raise node.fail(expected, v)
    if (gt is not None and not v > gt) or (ge is not None and not v >= ge) or (le is not None and not v <= le):
        raise node.fail(expected, v)
    return float(v)


def positive(node: Node) -> float:
    """A finite number > 0 (stiffness, mass, length...)."""
    return number(node, gt=0.0)


def non_negative(node: Node) -> float:
    """A finite number >= 0 (damping, void gap...)."""
    return number(node, ge=0.0)


def string(node: Node, choices: Iterable[str] | None = None, *, allow_empty: bool = False) -> str:
    """A string, optionally one of ``choices``.

    Raises:
        ConfigError: not a string, empty, or not one of the choices.
    """
    choices = tuple(choices) if choices is not None else None
    expected = f"one of {', '.join(repr(c) for c in choices)}" if choices else "a non-empty string"
    v = node.value
    if not isinstance(v, str) or (not allow_empty and not v.strip()) or (choices and v not in choices):
        raise node.fail(expected, v)
    return v


def boolean(node: Node) -> bool:
    """``true`` or ``false``.

    Raises:
        ConfigError: anything else.
    """
    if not isinstance(node.value, bool):
        raise node.fail("true or false", node.value)
    return node.value


def sequence(node: Node, *, min_len: int = 0) -> Iterator[Node]:
    """The items of a list as Nodes (``key[i]``).

    Raises:
        ConfigError: not a list, or shorter than ``min_len``.
    """
    v = node.value
    if not isinstance(v, list) or len(v) < min_len:
        raise node.fail(f"a list of at least {min_len} item(s)" if min_len else "a list", v)
    return (node.at(i, item) for i, item in enumerate(v))


def per_side(node: Node, sides: tuple[str, ...], check) -> tuple[float, ...]:
    """A value per side: a mapping ``{cess: v, 6ft: v}`` or one number for both sides.

    ``check`` is a number helper (:func:`positive`, :func:`non_negative`).

    Raises:
        ConfigError: as ``check``, or a mapping with missing/unknown sides.
    """
    if isinstance(node.value, dict):
        kids = mapping(node, sides)
        return tuple(check(kids[s]) for s in sides)
    return (check(node),) * len(sides)


_YAML11_EXP = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _fmt(x: float) -> str:
    return f"{x:g}"
