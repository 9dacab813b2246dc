# Bad-input fixture (tests/test_ident_bad_input.cc): line 32 repeats the time of line 30
data:
  file: time_not_increasing.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
