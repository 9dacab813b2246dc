# Same identification as crazyflie_real.yaml, reading the complete log in
# ../shared (relative to the repository root) with a row filter.
data:
  file: ../../../shared/data/crazyflie-3-agents/CA_210928_152943.txt
  time: tNow
  inputs: [uresX, uresY]
  outputs: [realX, realY]
  output_kind: position
  record: No
  filter: "state == 55 or state == 56"
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model:
  name: crazyflie_identified
  description: Crazyflie 2.0 velocity loop identified from the paper's 3-agent log
  order: [2, 10]
  select: bic
  criterion: increment
  dc_gain: unit
  min_damping_rate: 0.5
compare: [../../scenarios/models/crazyflie.yaml]
