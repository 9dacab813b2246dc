# Bad-input fixture (tests/test_ident_bad_input.cc): data.columns names 6 columns, the rows have 5
data:
  file: headerless.txt
  columns: [t, ux, uy, px, py, pz]
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
