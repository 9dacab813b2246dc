# Bad-input fixture (tests/test_ident_bad_input.cc): the data file does not exist
data:
  file: does_not_exist.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
