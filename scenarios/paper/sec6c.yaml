# Sec. VI-C of the paper: three quadrotors (the identified Crazyflie model) swap
# positions, tracking sinusoidal references with v^c_i = -1.7 (p_i - p^r_i) + dp^r_i/dt,
# c = cos(2 pi t / 15): p^r_1 = -[c, c], p^r_2 = [c - 0.23, c + 0.23],
# p^r_3 = [c + 0.23, c - 0.23] (planar: the paper's z = 1 is dropped). Both filters
# avoid collision (D = 0.2); RP's v*_1 changes suddenly (the paper sees it at t = 4.1 s),
# which shows as a much larger max |dv*|/dt for agent 1 than with RPRF.
# Agents start on their references, p_i(0) = p^r_i(0), at rest.
name: sec6c
description: Three quadrotors swapping positions (paper, Sec. VI-C)
safety:
  D: 0.2
  D_s: 0.3
  alpha_V: {family: linear, c: 0.3}
agents:
  - name: q1
    position: [-1.0, -1.0]
    command:
      type: tracking
      gain: 1.7
      reference: {type: sinusoid, center: [0, 0], amplitude: [-1, -1], phase: [0, 0], period: 15}
    actuation: {type: linear, model: ../models/crazyflie.yaml}
  - name: q2
    position: [0.77, 1.23]
    command:
      type: tracking
      gain: 1.7
      reference: {type: sinusoid, center: [-0.23, 0.23], amplitude: [1, 1], phase: [0, 0], period: 15}
    actuation: {type: linear, model: ../models/crazyflie.yaml}
  - name: q3
    position: [1.23, 0.77]
    command:
      type: tracking
      gain: 1.7
      reference: {type: sinusoid, center: [0.23, -0.23], amplitude: [1, 1], phase: [0, 0], period: 15}
    actuation: {type: linear, model: ../models/crazyflie.yaml}
filters:
  - {name: rp, type: rp, delta: 100}
  - name: rprf
    type: rprf
    delta: 100
    basis: {type: polygon, n_p: 11}
    c_K: 1
    c_P: 1
simulation: {dt: 0.001, dt_control: 0.001, duration: 15.0}
