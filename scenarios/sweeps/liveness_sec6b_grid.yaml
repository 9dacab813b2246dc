# Liveness over the Sec. VI-B start grid of sec6b_start_grid.yaml (21 x 21 starts around
# [-2, 2], 12 s each), beyond the paper: RP, RPRF and RPRF with the braking release, every
# command with the right-hand deadlock-breaking rule (scenarios/more/sec6b_liveness.yaml).
# Compare with sec6b_start_grid.yaml (the paper's filters, no deadlock breaking): its
# deadlocked_agents heatmap shows where RPRF stalls today. Plot with
# tools/plot_sweep.py OUT.h5 --metric deadlocked_agents (and --metric collision).
base: ../more/sec6b_liveness.yaml
seed: 1
axes:
  - {path: "agents[0].position[0]", linspace: [-3.0, -1.0, 21]}
  - {path: "agents[0].position[1]", linspace: [1.0, 3.0, 21]}
