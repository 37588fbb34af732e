# bad-input corpus (tests/data/bad/README.md): bogie.wheelbase_m is missing
name: bad_input_vehicle
description: "Mark IV coach values (config/vehicles/mark4_coach.yaml)"
source: "tests/data/bad"
car_body: {mass_kg: 35100, pitch_inertia_kg_m2: 1.55e+6}
bogie: {mass_kg: 3000, pitch_inertia_kg_m2: 1700}
bogie_centres_m: 16.0
wheelset: {mass_kg: 1500, wheel_radius_m: 0.457}
primary: {stiffness_kn_per_m: 1220, damping_kns_per_m: 4}
secondary: {stiffness_kn_per_m: 472, damping_kns_per_m: 22}
length_m: 23.5
first_axle_m: 2.45
static_axle_load_kn: 115.52
