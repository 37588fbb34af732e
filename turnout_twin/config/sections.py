"""Rail cross-sections: the catalogue ``config/rail_sections.yaml`` and turnout-local additions."""
from __future__ import annotations

import re
from dataclasses import dataclass

from .paths import display_name, rail_sections_path
from .schema import Node, load_yaml, mapping, positive, string

POISSON_RATIO = 0.3  # steel; G = E / (2 (1 + nu))
_SECTION_KEYS = ("mass_kg_per_m", "second_moment_cm4", "youngs_modulus_gpa", "source")
_NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")


@dataclass(frozen=True)
class RailSection:
    """One rail section, SI: mass per metre, second moment of area, Young's modulus, shear area (kappa A)."""

    name: str
    mass_kg_per_m: float
    second_moment_m4: float
    youngs_modulus_pa: float
    shear_area_m2: float | None
    source: str

    @property
    def shear_modulus_pa(self) -> float:
        return self.youngs_modulus_pa / (2.0 * (1.0 + POISSON_RATIO))


def parse_sections(node: Node) -> dict[str, RailSection]:
    """Parse a ``{NAME: {mass_kg_per_m, second_moment_cm4, youngs_modulus_gpa, shear_area_cm2?, source}}`` mapping.

    Raises:
        ConfigError: not a mapping, bad name, or an invalid section.
    """
    if not isinstance(node.value, dict):
        raise node.fail("a mapping of section name to section", node.value)
    out: dict[str, RailSection] = {}
    for raw_name, raw in node.value.items():
        name = str(raw_name)
        child = node.at(name, raw)
        if not _NAME.match(name):
            raise child.fail("a section name of letters, digits, '_', '-' or '.'", name)
        kids = mapping(child, _SECTION_KEYS, ("shear_area_cm2",))
        out[name] = RailSection(
            name=name,
            mass_kg_per_m=positive(kids["mass_kg_per_m"]),
            second_moment_m4=positive(kids["second_moment_cm4"]) * 1e-8,
            youngs_modulus_pa=positive(kids["youngs_modulus_gpa"]) * 1e9,
            shear_area_m2=positive(kids["shear_area_cm2"]) * 1e-4 if "shear_area_cm2" in kids else None,
            source=string(kids["source"]),
        )
    return out


def load_catalogue() -> dict[str, RailSection]:
    """The bundled section catalogue.

    Raises:
        ConfigError: missing or invalid ``rail_sections.yaml``.
    """
    path = rail_sections_path()
    root = load_yaml(path, display_name(path))
    kids = mapping(root, ("sections",), ("description", "source"))
    return parse_sections(kids["sections"])
