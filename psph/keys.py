"""Configuration keys: the :class:`Key` record, the one-line :class:`ConfigError`, and the
value checks shared by the core schema (:mod:`psph.config`) and the physics components
(:mod:`psph.physics`), each of which declares the keys it reads."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


class ConfigError(ValueError):
    """A scene file or override that cannot be used; the message is one line."""


@dataclass(frozen=True)
class Key:
    """One configuration key: default, type, unit, description and an optional check."""

    default: Any
    kind: type
    unit: str
    doc: str
    check: Callable[[Any], str | None] | None = None
    choices: tuple | None = None


def positive(v):
    """Check: v > 0."""
    return None if v > 0 else "must be > 0"


def nonneg(v):
    """Check: v >= 0."""
    return None if v >= 0 else "must be >= 0"


def open01(v):
    """Check: 0 < v < 1."""
    return None if 0 < v < 1 else "must lie in (0, 1)"


def angle(v):
    """Check: an angle in (0, 90) degrees."""
    return None if 0 < v < 90 else "must lie in (0, 90) degrees"


def angle0(v):
    """Check: an angle in [0, 90) degrees."""
    return None if 0 <= v < 90 else "must lie in [0, 90) degrees"
