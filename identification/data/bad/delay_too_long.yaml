# Bad-input fixture (tests/test_ident_bad_input.cc): a 60-sample delay on a 60-sample record
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2, delay: [0, 60]}
