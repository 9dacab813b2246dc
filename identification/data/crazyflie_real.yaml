# The paper's real flight log (../shared/data/crazyflie-3-agents, rows of phases
# 55 and 56 and the used columns, see README.md): three Crazyflies, input ures (v*),
# output the measured position (the model includes the integrator). Estimation on
# the RP phase (state == 55), validation on the RPRF phase (state == 56); one model
# for the three agents, fit reported per agent. Settings (identification/README.md):
# the fit minimises the step-mean velocity error (drift of the positions would
# dominate a position-error fit), the DC gain is constrained to the identity
# (Assumption 1), modes slower than 0.5 1/s are excluded, order by BIC.
data:
  file: crazyflie_rp_rprf.txt
  time: tNow
  inputs: [uresX, uresY]
  outputs: [realX, realY]
  output_kind: position
  record: No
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
