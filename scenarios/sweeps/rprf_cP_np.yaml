# RPRF on Sec. VI-B over its design parameters c_P x n_p (odd polygons 5..21): minimum
# distance, collision and max |dv*|/dt for each pair. RP is not run (filters: [rprf]).
base: ../paper/sec6b.yaml
seed: 1
filters: [rprf]
axes:
  - {path: "filters[1].c_P", logspace: [0.5, 8.0, 9]}
  - {path: "filters[1].basis.n_p", values: [5, 7, 9, 11, 13, 15, 17, 19, 21]}
