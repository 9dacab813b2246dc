# A small version of sec6b_start_grid.yaml (5 x 5 start positions) for `reproduce` and CI.
base: ../paper/sec6b.yaml
seed: 1
axes:
  - {path: "agents[0].position[0]", linspace: [-3.0, -1.0, 5]}
  - {path: "agents[0].position[1]", linspace: [1.0, 3.0, 5]}
