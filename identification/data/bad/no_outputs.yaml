# Bad-input fixture (tests/test_ident_bad_input.cc): ny = 0
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: []

model: {order: 2}
