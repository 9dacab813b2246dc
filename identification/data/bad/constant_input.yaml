# Bad-input fixture (tests/test_ident_bad_input.cc): input ux is constant
data:
  file: constant_input.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
