name: traffic_growth
description: "50 % more trains of every type (same speeds and vehicles)"
source: "assumption: traffic growth of 50 % (about 10 years at 4 % a year), applied from the start"
changes:
  traffic_factor: 1.5
