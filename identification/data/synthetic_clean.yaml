# Noiseless synthetic log from the SPEC section 4 model (tools/make_synthetic_log.py
# --agents 2 --est 400 --val 200 --jitter 0.1 --drop 0.02 --seed 1): positions of two
# agents, uneven steps (+-10 %, 2 % of samples missing). Identification must recover
# the model: fit >= 99.9 %, poles within 0.1 %.
data:
  file: synthetic_clean.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  record: No
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model: {name: synthetic_clean, order: 8}
compare: [../../scenarios/models/crazyflie.yaml]
