# Bad-input fixture (tests/test_ident_bad_input.cc): a malformed row filter
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  filter: "t >> 1"
model: {order: 2}
