# bad-input corpus (tests/data/bad/README.md): bearers[3] has no x_m
name: bad_input_base
description: "six bearers of plain line: the valid base the bad turnouts are derived from"
source: "tests/data/bad (values of config/turnouts/plain_60e1.yaml)"
sides: [cess, 6ft]
rail_segments:
  - {first_bearer: B001, last_bearer: B006, section: 60E1, rails_per_side: 1}
pad:
  stiffness_kn_per_mm: 120
  damping_kns_per_m: 40
  source: "plain_60e1"
trackbed:
  stiffness_kn_per_mm: 60
  damping_kns_per_m: 80
  source: "plain_60e1"
bearer_defaults:
  length_m: 2.6
  mass_kg: 280
  width_m: 0.30
  rail_gauge_m: 1.5
bearers:
  - {id: B001, x_m: 0.0}
  - {id: B002, x_m: 0.6}
  - {id: B003, x_m: 1.2, trackbed_stiffness_kn_per_mm: {cess: 45, 6ft: 45}, source: "a softer bearer"}
  - {id: B004}
  - {id: B005, x_m: 2.4}
  - {id: B006, x_m: 3.0}
sensors:
  defaults: {kind: geophone, natural_frequency_hz: 4.5, damping_ratio: 0.6}
  instrument_all_bearer_ends: true
crossing: null
