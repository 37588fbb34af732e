"""Configuration as data: turnout, vehicle and traffic YAML files, validated on load.

Everything is SI after loading. A bad file raises one :class:`ConfigError` naming
the file, the key path and what was expected. See ``config/README.md`` for the schema.
"""
from __future__ import annotations

from .errors import ConfigError
from .paths import bundled_names, config_dirs, config_path
from .sections import RailSection, load_catalogue
from .traffic import Dip, Traffic, TrainType, load_traffic
from .turnout import Crossing, SensorChannel, Turnout, load_turnout
from .turnout_parts import SIDES
from .vehicle import GRAVITY, Vehicle, hertz_constant_default, load_vehicle

__all__ = [
    "ConfigError", "SIDES", "config_path", "config_dirs", "bundled_names",
    "Turnout", "Crossing", "SensorChannel", "load_turnout",
    "Vehicle", "load_vehicle", "GRAVITY", "hertz_constant_default",
    "Traffic", "TrainType", "Dip", "load_traffic",
    "RailSection", "load_catalogue",
]
