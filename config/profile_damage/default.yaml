# How the forecast evolves the crossing's rail profiles (turnout_twin.wear.evolution,
# docs/physics.md#profile-evolution). Numbers here are modelling choices, not data of a turnout.
source: "assumptions of the twin: sections every 0.1 m over the crossing's damage zone [Six 2023, Figs. 8-9: 0-1.6 m after the intersection point]; a spread of the wheels' lateral position as the lateral path's load cases [Nicklisch 2010, section 4.1]"
sections:
  from_m: 0.1          # from the nose's intersection point (where its width extrapolates to zero)
  to_m: 1.5
  step_m: 0.1
wheels: S1002          # a wheel set of turnout_twin.lateral (S1002, synthetic, synthetic_15, a file)
# the wheelset's lateral position over the crossing (mm toward the crossing rail's flange side), with weights:
# the check rail holds the wheelset within a few mm at the nose
lateral_mm: [-2.0, 0.0, 2.0]
lateral_weights: [0.25, 0.5, 0.25]
cell_mm: 0.25          # lateral grid of the sections
smoothing_mm: 2.0      # each update's change is smoothed (area kept) over about this length: the patches' scale
# Resolution of the march (docs/physics.md#profile-evolution, convergence): the tables' pressures are those of the
# profile when they were made, so a ratchet between recomputations runs at the pressure of a less conformal
# profile. At 0.1 / 0.05 mm the nose's shape change came out 1.6-1.9x that of a 4x finer march; at 0.01 / 0.01
# mm it is within 4-16 % of it (se_60e1_760_1in15 under manchester_15_profiles, 1-2 MGT), at 1.6x the cost.
recompute_mm: 0.01     # the contact tables are recomputed once the profile moved this much since the last ones
step_mm: 0.01          # adaptive updates: each moves a section by about this much (a step moving it twice as far is made again, shorter)
first_step_axles: 200  # the first update's axle passes (the next ones sized from the change they made)
materials:
  crossing_nose: r350ht
  wing_rail: r350ht
