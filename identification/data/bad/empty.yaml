# Bad-input fixture (tests/test_ident_bad_input.cc): an empty data file
data:
  file: empty.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
