# Bad-input fixture (tests/test_ident_bad_input.cc): a header without data rows
data:
  file: header_only.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position

model: {order: 2}
