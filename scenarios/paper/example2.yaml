# Example 2 of the paper [example.Not Lipschitz]: the QP with a relaxation parameter
# (RP) is always feasible, but its solution is not Lipschitz in the agent position:
# the map of |v*_1| over p_1 jumps near p_1 = 0, where the active constraint normals
# of the two obstacles become parallel. `safeqp map` prints the map's Lipschitz
# figure max |dv*|/|dp|; it grows as the grid is refined (a jump), unlike Example 3.
name: example2
description: RP map of |v*| over the agent position (paper, Example 2)
safety:
  D: 0.6
  D_s: 0.68
  alpha_V: {family: linear, c: 1.0}
obstacles:
  - {name: p2, position: [0.5, 0.5]}
  - {name: p3, position: [-0.5, -0.5]}
agents:
  - name: p1
    position: [0.0, 0.0]
    command: {type: constant, velocity: [1.0, -1.0]}
filters:
  - {name: rp, type: rp, delta: 100}
map:
  agent: 0
  x: [-1.5, 1.5, 301]
  y: [-1.5, 1.5, 301]
