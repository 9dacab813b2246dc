# Synthetic log from the SPEC section 4 model with motion-capture-like noise
# (tools/make_synthetic_log.py --agents 2 --est 400 --val 200 --jitter 0.1 --drop 0.02
# --pos-noise 0.001 --vel-noise 0.02 --seed 2). The true model is compared on the
# same data: its fit is the noise floor.
data:
  file: synthetic_noisy.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  record: No
split: {by: filter, estimation: "state == 55", validation: "state == 56"}
model: {name: synthetic_noisy, order: 8}
compare: [../../scenarios/models/crazyflie.yaml]
