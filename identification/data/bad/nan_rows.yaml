# Bad-input fixture (tests/test_ident_bad_input.cc): two rows with NaN / empty fields (lines 27 and 42): dropped with a warning
data:
  file: nan_rows.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  min_segment_samples: 10

model: {order: 2}
