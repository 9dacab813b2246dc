# Bad-input fixture (tests/test_ident_bad_input.cc): the output column pz does not exist
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, pz]
  output_kind: position

model: {order: 2}
