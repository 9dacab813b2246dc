# Irregularly sampled synthetic log (bench/ident/ident_bench.py writes irregular.txt
# beside a copy of this file): the SPEC section 4 model, one agent, positions with
# 1 mm noise, lognormal steps of 16-600 ms, timestamps with 7 decimals.
data:
  file: irregular.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  record: No
  max_gap_factor: 20           # keep the long steps inside the segment
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model: {name: irregular, order: [2, 10], selection: bic}
compare: [SPEC_MODEL]   # replaced by the absolute path of scenarios/models/crazyflie.yaml
