# bad-input corpus (tests/data/bad/README.md): days_per_year is missing
name: bad_input_traffic
source: "tests/data/bad"
trains:
  - {name: coaches, consist: [{vehicle: mark4_coach, count: 4}], trains_per_day: 40, speed_kmh: {mean: 100, std: 5}}
