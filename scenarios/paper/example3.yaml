# Example 3 of the paper [example.feasible_region]: the QP with a relaxation
# parameter and a reshaped feasible set (RPRF, pentagon basis n_p = 5) on the same
# scene as Example 2. Its map of |v*_1| is Lipschitz: the figure max |dv*|/|dp|
# stays bounded as the grid is refined. The feasible sets of RP and RPRF in
# v*-space are drawn at p_1 = [-0.4, 0.4] (the paper's reshaping figure).
name: example3
description: RPRF map of |v*| and the reshaped feasible set (paper, Example 3)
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
  - name: rprf
    type: rprf
    delta: 100
    basis: {type: polygon, n_p: 5}
    c_K: 1
    c_P: 2.5
  - {name: rp, type: rp, delta: 100}
map:
  agent: 0
  x: [-1.5, 1.5, 301]
  y: [-1.5, 1.5, 301]
  feasible_sets_at: [-0.4, 0.4]
  feasible_box: 3.0
