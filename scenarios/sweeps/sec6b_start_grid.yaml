# Sec. VI-B start positions over a grid upstream of the gap, RP vs RPRF: where does RP
# collide and RPRF hold? 21 x 21 start positions around [-2, 2], 12 s each at dt = 1 ms.
# Plot with tools/plot_sweep.py OUT.h5 (heatmaps per filter, RP minus RPRF, histograms).
base: ../paper/sec6b.yaml
seed: 1
axes:
  - {path: "agents[0].position[0]", linspace: [-3.0, -1.0, 21]}
  - {path: "agents[0].position[1]", linspace: [1.0, 3.0, 21]}
