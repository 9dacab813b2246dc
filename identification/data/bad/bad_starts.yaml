# Bad-input fixture (tests/test_ident_bad_input.cc): model.starts out of range
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
model: {order: 2, starts: 0}
