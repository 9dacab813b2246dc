# Bad-input fixture (tests/test_ident_bad_input.cc): a filter that keeps no rows
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
  filter: "t > 100"
model: {order: 2}
