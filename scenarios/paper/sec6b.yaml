# Sec. VI-B of the paper: one quadrotor (the identified Crazyflie model) flies with the
# constant command v^c = [2, -2] through the gap between two obstacles. The RP filter's
# v* jumps where the obstacle constraints become parallel; the actuation dynamics turn
# the jump into an overshoot and RP collides (min_distance < D = 0.6). RPRF keeps v*
# Lipschitz and passes between the obstacles without collision. The paper gives no
# initial state: the agent starts upstream of the gap at p(0) = [-2, 2], at rest (z(0) = 0).
name: sec6b
description: One quadrotor between two obstacles, RP collides and RPRF does not (paper, Sec. VI-B)
safety:
  D: 0.6
  D_s: 0.65
  alpha_V: {family: linear, c: 0.75}
obstacles:
  - {name: o1, position: [0.5, 0.5]}
  - {name: o2, position: [-0.5, -0.5]}
agents:
  - name: q1
    position: [-2.0, 2.0]
    command: {type: constant, velocity: [2.0, -2.0]}
    actuation: {type: linear, model: ../models/crazyflie.yaml}
filters:
  - {name: rp, type: rp, delta: 100}
  - name: rprf
    type: rprf
    delta: 100
    basis: {type: polygon, n_p: 11}
    c_K: 1
    c_P: 2.8284271247461903
simulation: {dt: 0.001, dt_control: 0.001, duration: 12.0}
