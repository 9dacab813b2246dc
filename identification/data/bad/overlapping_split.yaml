# Bad-input fixture (tests/test_ident_bad_input.cc): split filters that overlap
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

split: {by: filter, estimation: "t < 2", validation: "t > 1"}
model: {order: 2}
