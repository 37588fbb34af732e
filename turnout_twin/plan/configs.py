"""Resolving and reading the plan's config files: ``config/limits``, ``config/regimes``, ``config/scenarios``.

A bare name means ``<config dir>/<kind>/<name>.yaml`` (the directories of
``turnout_twin.config.config_dirs``), anything with a slash or a ``.yaml`` suffix is a
path. Files are read with the hardened loader of ``turnout_twin.config.schema``
(bounded, no duplicate keys, plain YAML) and checked key by key; every error is one
:class:`ConfigError` line naming the file and the key.
"""
from __future__ import annotations

import os
from pathlib import Path

from turnout_twin.config import ConfigError, bundled_names
from turnout_twin.config.paths import config_path, display_name
from turnout_twin.config.schema import Node, load_yaml

__all__ = ["plan_config_path", "read_plan_config", "bundled"]

KINDS = ("limits", "regimes", "scenarios")


def bundled(kind: str) -> list[str]:
    return bundled_names(kind)


def plan_config_path(kind: str, name_or_path: str | os.PathLike[str]) -> Path:
    """The file of a limits / regimes / scenarios config.

    Raises:
        ConfigError: no such file (what was looked for and the bundled names).
    """
    if kind not in KINDS:
        raise ConfigError(f"unknown plan config kind {kind!r}; expected one of {', '.join(KINDS)}")
    return config_path(kind, name_or_path)


def read_plan_config(kind: str, name_or_path: str | os.PathLike[str]) -> tuple[Node, Path]:
    path = plan_config_path(kind, name_or_path)
    return load_yaml(path, display_name(path)), path
