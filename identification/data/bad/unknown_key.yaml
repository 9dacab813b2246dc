# Bad-input fixture (tests/test_ident_bad_input.cc): an unknown key
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  colour: red
model: {order: 2}
