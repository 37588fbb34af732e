name: stiff_crossing_support
description: "stiff rail pads (500 kN/mm) within 11 m of the crossing transition (seed 001)"
source: "seed 001 section 3.2 (85 vs 500 MN/m); the 11 m: assumption"
changes:
  pad_stiffness_kn_per_mm: 500.0
  pad_within_m_of_crossing: 11.0
