# The noiseless synthetic log with measured velocities as outputs (no integrator).
data:
  file: synthetic_clean.txt
  time: t
  inputs: [ux, uy]
  outputs: [vx, vy]
  output_kind: velocity
  record: No
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model: {name: synthetic_clean_velocity, order: 8}
compare: [../../scenarios/models/crazyflie.yaml]
