# Example 1 of the paper [example.infeasible]: one agent at the origin between two
# obstacles, with the safety margin extended to D_s = 1 to absorb velocity-tracking
# errors. The conventional QP's two constraints -phat_j^T v* <= -(1/|pt_j| - 1/D_s)
# point in opposite directions and cannot both hold: `safeqp qp` reports the QP
# infeasible and names the two conflicting obstacle constraints.
name: example1
description: Conventional QP with an extended safety margin is infeasible (paper, Example 1)
safety:
  D: 0.6
  D_s: 1.0
  alpha_V: {family: linear, c: 1.0}
obstacles:
  - {name: p2, position: [0.5, 0.5]}
  - {name: p3, position: [-0.5, -0.5]}
agents:
  - name: p1
    position: [0.0, 0.0]
    command: {type: constant, velocity: [1.0, -1.0]}
filters:
  - {name: conventional, type: conventional}
