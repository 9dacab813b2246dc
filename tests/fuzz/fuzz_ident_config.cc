// libFuzzer harness: the identification config reader and the model-file
// reader on arbitrary text (written next to links to identification/data, so
// data files and "../../scenarios/models/..." resolve).
#include <cstdint>
#include <vector>

#include "fuzz_util.h"
#include "safeqp/ident/ident_config.h"
#include "safeqp/ident/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string path = safeqp_fuzz::WriteInput("work/data/fuzz.yaml", data, size);
  safeqp::ident::IdentConfig config;
  std::vector<safeqp::LoadMessage> errors, warnings;
  safeqp::ident::ReadIdentConfig(path, &config, &errors, &warnings);
  safeqp::ident::LinearModelFile model;
  std::vector<safeqp::LoadMessage> model_errors;
  safeqp::ident::ReadModelFile(path, &model, &model_errors);
  return 0;
}
