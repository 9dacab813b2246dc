# Sec. VI-B (scenarios/paper/sec6b.yaml) with the liveness options, beyond the paper. From
# some starts upstream of the gap the paper's RPRF stalls in front of the obstacles for the
# rest of the run without braking (|v*| ~ 1e-6, d_i ~ delta): a deadlock. Here every
# command breaks deadlocks with the right-hand rule (v^c rotated by -pi/4 for 1 s after
# 0.5 s stuck), and a third filter, rprf_release, also releases braking once the reshaped
# set is non-empty again (ramp 0.5 s). The filters' parameters are the paper's.
name: sec6b_liveness
description: Sec. VI-B with deadlock breaking (right-hand rule) and a braking release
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
  - name: rprf_release
    type: rprf
    delta: 100
    basis: {type: polygon, n_p: 11}
    c_K: 1
    c_P: 2.8284271247461903
    braking: {release: when_feasible, ramp: 0.5}
simulation: {dt: 0.001, dt_control: 0.001, duration: 12.0, deadlock_breaking: {rule: right_hand}}
