// Bad input to `safeqp identify` / `safeqp verify` (fixtures in
// identification/data/bad/, each config names its defect): every case is a
// clear error naming the file, line and column, or a documented warning with
// the identification still carried out; never a crash, never a silent model.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "safeqp/ident/identify.h"
#include "safeqp/ident/model_file.h"

namespace {

using Catch::Matchers::Contains;
using safeqp::LoadMessage;
using namespace safeqp::ident;

std::string Bad(const std::string& name) {
  return std::string(SAFEQP_SOURCE_DIR) + "/identification/data/bad/" + name;
}

struct Outcome {
  int rc = -1;  ///< 0 identified, 2 bad input; -2 the config itself was refused.
  std::string errors, warnings;
};

Outcome IdentifyFixture(const std::string& config) {
  Outcome o;
  IdentConfig c;
  std::vector<LoadMessage> errors, warnings;
  if (!ReadIdentConfig(Bad(config), &c, &errors, &warnings)) {
    o.rc = -2;
  } else {
    IdentifyReport r;
    // As the command's exit code: 2 for bad input.
    o.rc = Identify(c, &r, &errors) == safeqp::ident::IdentifyOutcome::kBadInput ? 2 : 0;
    warnings.insert(warnings.end(), r.warnings.begin(), r.warnings.end());
  }
  for (const LoadMessage& e : errors) o.errors += e.ToString() + "\n";
  for (const LoadMessage& w : warnings) o.warnings += w.ToString() + "\n";
  return o;
}

}  // namespace

TEST_CASE("identify: a missing column is an error listing the available ones", "[ident]") {
  const Outcome o = IdentifyFixture("missing_column.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors,
             Contains("good.txt:1: no column named 'pz'; the columns are: t, ux, uy, px, py"));
}

TEST_CASE("identify: a non-numeric field is an error at its line and column", "[ident]") {
  const Outcome o = IdentifyFixture("non_numeric.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("non_numeric.txt:19:3: column 3 'uy': not a number: 'abc'"));
}

TEST_CASE("identify: time that does not increase is an error at its line", "[ident]") {
  const Outcome o = IdentifyFixture("time_not_increasing.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors,
             Contains("time_not_increasing.txt:32:1: column 1 't': time is not increasing"));
}

TEST_CASE("identify: a constant input is refused as not exciting", "[ident]") {
  const Outcome o = IdentifyFixture("constant_input.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("column 'ux': input is constant (0.25)"));
  CHECK_THAT(o.errors, Contains("does not excite"));
}

TEST_CASE("identify: NaN rows are dropped with a located warning, or refused on request",
          "[ident]") {
  const Outcome dropped = IdentifyFixture("nan_rows.yaml");
  CHECK(dropped.rc <= 1);
  CHECK(dropped.errors.empty());
  CHECK_THAT(dropped.warnings,
             Contains("nan_rows.txt:27:4: warning: column 4 'px': 2 row(s) with an empty or NaN"));
  const Outcome refused = IdentifyFixture("nan_rows_error.yaml");
  CHECK(refused.rc == 2);
  CHECK_THAT(refused.errors, Contains("nan_rows.txt:27:4: column 4 'px': empty or NaN value"));
  CHECK_THAT(refused.errors, Contains("nan_rows.txt:42:5: column 5 'py': empty or NaN value"));
}

TEST_CASE("identify: too few samples for the order is an error with the counts", "[ident]") {
  const Outcome o = IdentifyFixture("too_few_samples.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("too few samples for order 12"));
  CHECK_THAT(o.errors, Contains("need at least"));
}

TEST_CASE("identify: malformed files and configs are located errors", "[ident]") {
  struct Case {
    const char* config;
    int rc;
    const char* fragment;
  };
  const Case cases[] = {
      {"ragged_row.yaml", 2, "ragged_row.txt:14: row has 4 fields but the header has 5"},
      {"empty.yaml", 2, "empty.txt: the file is empty (no header row)"},
      {"header_only.yaml", 2, "header_only.txt:1: the file has a header but no data rows"},
      {"missing_file.yaml", 2, "does_not_exist.txt: cannot open data file"},
      {"no_estimation_rows.yaml", 2, "no estimation data"},
      {"overlapping_split.yaml", 2, "good.txt:23: 19 row(s) match both split.estimation (t < 2)"},
      {"bad_filter.yaml", -2,
       "bad_filter.yaml:8:11: data.filter: at character 4 of \"t >> 1\": expected a number"},
      {"unknown_key.yaml", -2, "unknown_key.yaml:8:3: data.colour: unknown key 'colour'"},
      {"select_twice.yaml", -2,
       "select_twice.yaml:9:48: model.selection: give either select or selection"},
      {"bad_starts.yaml", -2, "bad_starts.yaml:8:27: model.starts: must be an integer in [1, 8]"},
  };
  for (const Case& c : cases) {
    INFO(c.config);
    const Outcome o = IdentifyFixture(c.config);
    CHECK(o.rc == c.rc);
    CHECK_THAT(o.errors, Contains(c.fragment));
  }
}

TEST_CASE("verify: malformed model files are located errors", "[ident]") {
  struct Case {
    const char* file;
    const char* fragment;
  };
  const Case cases[] = {
      {"ragged_model.yaml", "ragged_model.yaml:4:5: A[1]: has 1 entries but row 0 has 2"},
      {"non_numeric_model.yaml",
       "non_numeric_model.yaml:3:6: B[0][0]: expected a number, got 'one'"},
      {"shape_model.yaml", "shape_model.yaml:3:4: B: must be 1x1"},
      {"does_not_exist.yaml",
       "does_not_exist.yaml: cannot open YAML file: No such file or directory"},
  };
  for (const Case& c : cases) {
    INFO(c.file);
    LinearModelFile m;
    std::vector<LoadMessage> errors;
    CHECK_FALSE(ReadModelFile(Bad(c.file), &m, &errors));
    std::string all;
    for (const LoadMessage& e : errors) all += e.ToString() + "\n";
    CHECK_THAT(all, Contains(c.fragment));
  }
  // A well-formed unstable model is read (verification reports it).
  LinearModelFile m;
  std::vector<LoadMessage> errors;
  CHECK(ReadModelFile(Bad("unstable_model.yaml"), &m, &errors));
}

TEST_CASE("identify: a delay longer than the record is an error at model.delay", "[ident]") {
  const Outcome o = IdentifyFixture("delay_too_long.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("delay_too_long.yaml:9:"));
  CHECK_THAT(o.errors,
             Contains("model.delay: a delay of 60 samples is not shorter than the record"));
  CHECK_THAT(o.errors, Contains("has 60 samples"));
}

TEST_CASE("identify: no output column (ny = 0) is an error at data.outputs", "[ident]") {
  const Outcome o = IdentifyFixture("no_outputs.yaml");
  CHECK(o.rc == -2);
  CHECK_THAT(o.errors, Contains("no_outputs.yaml:6:"));
  CHECK_THAT(o.errors, Contains("data.outputs: expected at least one name"));
}

TEST_CASE("identify: detrending a record shorter than the order is an error at data.detrend",
          "[ident]") {
  const Outcome o = IdentifyFixture("detrend_short.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("detrend_short.yaml:9:"));
  CHECK_THAT(o.errors, Contains("short_records.txt lines 2-4 has 3 samples, not more than the "
                                "model order 4"));
}

TEST_CASE("identify: a headerless row whose field count differs from data.columns is an error",
          "[ident]") {
  const Outcome o = IdentifyFixture("headerless_columns.yaml");
  CHECK(o.rc == 2);
  CHECK_THAT(o.errors, Contains("headerless.txt:1: row has 5 fields but data.columns names 6"));
}
