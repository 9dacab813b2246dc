# As crazyflie_real.yaml, but with one SISO model per axis (uresX -> x velocity,
# uresY -> y velocity; model.structure: diagonal), orders 1..5 per axis selected
# by BIC on each axis, assembled block-diagonally.
data:
  file: crazyflie_rp_rprf.txt
  time: tNow
  inputs: [uresX, uresY]
  outputs: [realX, realY]
  output_kind: position
  record: No
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model:
  name: crazyflie_identified_diagonal
  description: Crazyflie 2.0 velocity loop, one model per axis, from the paper's 3-agent log
  order: [1, 5]
  structure: diagonal
  select: bic
  criterion: increment
  dc_gain: unit
  min_damping_rate: 0.5
  max_iterations: 2000
compare: [../../scenarios/models/crazyflie.yaml]
