# Bad-input fixture (tests/test_ident_bad_input.cc): detrend on records of 3 samples, order 4
data:
  file: short_records.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  record: No
  min_segment_samples: 3
  detrend: mean

model: {order: 4}
