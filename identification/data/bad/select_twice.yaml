# Bad-input fixture (tests/test_ident_bad_input.cc): select and its older spelling
# selection given together
data:
  file: good.txt
  time: t
  inputs: [ux, uy]
  outputs: [px, py]
  output_kind: position
model: {order: [1, 2], select: aic, selection: bic}
