# Bad-input fixture (tests/test_ident_bad_input.cc): order 12 on 60 samples
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 12}
