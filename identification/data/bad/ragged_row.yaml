# Bad-input fixture (tests/test_ident_bad_input.cc): line 14 has 4 fields, the header 5
data:
  file: ragged_row.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
