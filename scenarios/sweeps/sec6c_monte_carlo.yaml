# Monte Carlo over actuation-model uncertainty for Sec. VI-C: each of the three quadrotors
# gets its own time-scale factor s = exp(sigma N(0,1)) (poles scaled by 1/s, DC gain kept)
# drawn from the run's seed; sigma itself is sampled log-uniformly in [0.05, 0.5].
# 200 samples x RP and RPRF. Plot with tools/plot_sweep.py OUT.h5 (rates per bin of sigma, histograms).
base: ../paper/sec6c.yaml
seed: 7
random:
  count: 200
  params:
    - {path: "agents[0].actuation.uncertainty.time_scale_sigma", log_uniform: [0.05, 0.5]}
axes:
  - zip:
      - {path: "agents[1].actuation.uncertainty.time_scale_sigma", values: [0.2]}
      - {path: "agents[2].actuation.uncertainty.time_scale_sigma", values: [0.2]}
