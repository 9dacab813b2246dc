# Bad-input fixture (tests/test_ident_bad_input.cc): the same rows with on_nan: error
data:
  file: nan_rows.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  min_segment_samples: 10
  on_nan: error
model: {order: 2}
