# Noiseless synthetic log from the SPEC section 4 model with irregular sampling
# (tools/make_synthetic_log.py --agents 2 --est 400 --val 200 --log-jitter 0.6
# --step-min 0.016 --step-max 0.6 --tick 1e-7 --decimals 7 --seed 3): lognormal steps
# of 16-600 ms around 50 ms, timestamps to 1e-7 s, so almost every step is distinct.
# Identification must recover the model: poles within 1 %.
data:
  file: synthetic_irregular.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  record: No
  max_gap_factor: 20           # keep the long steps inside the segments
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model: {name: synthetic_irregular, order: 8}
compare: [../../scenarios/models/crazyflie.yaml]
