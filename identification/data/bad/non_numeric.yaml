# Bad-input fixture (tests/test_ident_bad_input.cc): line 19 has a non-numeric field 'abc' (column ux)
data:
  file: non_numeric.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
