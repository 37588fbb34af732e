# Manchester benchmark passenger coach (Iwnicki 1998, "Manchester benchmarks for rail
# vehicle simulation", Veh. Syst. Dyn. 30(3-4)), the vehicle of seed 000 and the base of
# seed 003's half-vehicle. Values as digested in MODELS.md section 2 ("as encoded in
# public benchmark codes"); checked against the seeds: seed 000 says "the 11 tonnes axle
# load of the Manchester Benchmark vehicle" (masses below give 11.12 t, within 1.1 %)
# and G = 5.13e-8 for the Hertz spring (the default from R = 0.46 m gives 5.13e-8).
name: manchester_coach
description: "Manchester benchmark passenger coach, vertical model"
source: "Iwnicki 1998 (cited as [12] in seed 000, [14] in seed 003) via MODELS.md section 2; length and first axle: assumptions"
car_body:
  mass_kg: 32000               # MODELS.md section 2 (Iwnicki 1998)
  pitch_inertia_kg_m2: 1.97e+6  # MODELS.md section 2
bogie:
  mass_kg: 2615                # MODELS.md section 2, one bogie frame
  pitch_inertia_kg_m2: 1476    # MODELS.md section 2
  wheelbase_m: 2.56            # MODELS.md section 2
bogie_centres_m: 19.0          # MODELS.md section 2
wheelset:
  mass_kg: 1813                # MODELS.md section 2
  wheel_radius_m: 0.46         # MODELS.md section 2
primary:
  stiffness_kn_per_m: 1220     # MODELS.md section 2, vertical, per axle box
  damping_kns_per_m: 4         # MODELS.md section 2, per axle box
secondary:
  stiffness_kn_per_m: 430      # MODELS.md section 2, vertical, per bogie side
  damping_kns_per_m: 20        # MODELS.md section 2, per bogie side
length_m: 25.0                 # assumption: bogie centres 19 m + 3 m overhang each end (not in the seeds)
first_axle_m: 1.72             # = (25.0 - 19.0 - 2.56) / 2, follows from the assumed length
static_axle_load_kn: 109.1     # = (32000 + 2*2615 + 4*1813) kg * 9.81 / 4; seed 000: "11 tonnes axle load" (107.9 kN, 1.1 % lower)
# hertz_constant_m_per_n23 omitted: default 4.57e-8 R^-0.149 = 5.13e-8 m/N^(2/3) (seed 000)
