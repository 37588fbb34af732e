"""Cross-sections of a crossing (wing rail and nose side by side) from the parametric NominalCrossing.

The heights are those of turnout_twin.ingest.crossing.NominalCrossing (the VTI's crossing:
wing-rail top flat then falling, nose tip below it and rising, crown radius, head width,
the nose widening by 1/N per metre); this module adds what the vertical model does not
need: where the two heads lie across the track. In the section's axes (mm, z up, gauge side
toward negative y) the nose's running edge lies at y = 0 on the route's gauge line and the
nose grows toward the field side; the wing rail's edge lies a flangeway beyond the nose's
far edge. The heads' edges are rounded with the 60E1 gauge-corner radius of 13 mm (or half
the nose's width where it is narrower). The flangeway and the corner radius are
assumptions (docs/physics.md), not a measured crossing.

NominalCrossing's tops are the VTI's *wheel trajectory* (its upper envelope is the height
the wheel rides at). Given a ``reference_wheel`` (a new profile, centred in the track), each
head's crown is set at that top plus the reference wheel's profile height above the head's
crown centre, so a new wheel rides the VTI's trajectory: the crossing is shaped for the
new wheel as a designer shapes it. Without one, the tops are taken as rail heights.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from turnout_twin.ingest.crossing import NominalCrossing

from .profiles import Profile

#: the parts of a crossing section, in Profile.part_names order
PARTS = ("crossing_nose", "wing_rail")


#: the nose's blunt tip (m): it is this wide where its width, 1 / N per metre from the intersection
#: point, would be less (assumption: a 10 mm tip, the usual order of a cast or welded nose)
NOSE_TIP_WIDTH_M = 0.01


@dataclass(frozen=True)
class CrossingLayout:
    """Across-track layout of a crossing's heads (mm)."""

    geometry: NominalCrossing = field(default_factory=NominalCrossing)
    flangeway_mm: float = 40.0          # assumption: a flangeway of 38-45 mm is usual at the nose
    corner_radius_mm: float = 13.0      # 60E1 gauge corner (EN 13674-1)
    points: int = 161
    reference_wheel: Profile | None = None
    #: the reference wheel profile's origin in the section's axes: a centred wheelset's wheel
    #: (flange back 1360 mm, origin 70 mm outside it) over a gauge line at 717.5 mm
    wheel_origin_mm: float = 1360.0 / 2 + 70.0 - 1435.0 / 2

    def wheel_height_mm(self, y_section_mm: float) -> float:
        """The reference wheel's profile height (z up) above a point of the section; 0 without a wheel."""
        w = self.reference_wheel
        if w is None:
            return 0.0
        return float(np.interp(y_section_mm - self.wheel_origin_mm, w.y_mm, w.z_mm))

    def nose_width_mm(self, x_m: float) -> float:
        g = self.geometry
        return 1000.0 * min(g.head_width_m, max(NOSE_TIP_WIDTH_M, x_m / g.crossing_angle_ratio))


def _head(y0: float, width: float, top: float, crown_r: float, corner_r: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A rail head from y0 to y0 + width (mm): crown parabola of radius crown_r, edges rounded by corner_r."""
    r = min(corner_r, width / 2.0)
    y = np.linspace(y0, y0 + width, n)
    c = y0 + width / 2.0
    z = top - (y - c) ** 2 / (2.0 * crown_r)
    d = np.clip(np.abs(y - c) - (width / 2.0 - r), 0.0, None)   # depth into the corner zone
    z = z - (r - np.sqrt(np.clip(r * r - d * d, 0.0, None)))
    return y, z


def crossing_section(x_m: float, layout: CrossingLayout | None = None, *, lowering_mm: float = 0.0) -> Profile:
    """The wing rail and (beyond the nose tip, x > 0) the nose at x metres from the nose tip, as one profile."""
    lay = layout or CrossingLayout()
    g = lay.geometry
    crown = g.crown_radius_m * 1000.0
    ys, zs, parts = [], [], []
    w = lay.nose_width_mm(x_m)
    if x_m > 0:
        top = 1000.0 * g.top("crossing_nose", x_m) + lay.wheel_height_mm(w / 2.0) - lowering_mm
        y, z = _head(0.0, w, top, crown, lay.corner_radius_mm, lay.points)
        ys.append(y)
        zs.append(z)
        parts.append(np.zeros(y.size, dtype=np.int64))
    wing_y0 = w + lay.flangeway_mm
    head = 1000.0 * g.head_width_m
    top = 1000.0 * g.top("wing_rail", x_m) + lay.wheel_height_mm(wing_y0 + head / 2.0) - lowering_mm
    y, z = _head(wing_y0, head, top, crown, lay.corner_radius_mm, lay.points)
    ys.append(y)
    zs.append(z)
    parts.append(np.ones(y.size, dtype=np.int64))
    return Profile(np.concatenate(ys), np.concatenate(zs), name=f"crossing@{x_m:g}m", part=np.concatenate(parts),
                   part_names=PARTS)


def nose_load_share(patches: list, total_n: float) -> float:
    """The fraction of a wheel's normal load the nose carries (patches of turnout_twin.contact.api)."""
    nose = sum(p.fn_n * math.cos(p.contact_angle_rad) for p in patches if p.part == "crossing_nose")
    return float(nose / total_n) if total_n > 0 else 0.0
