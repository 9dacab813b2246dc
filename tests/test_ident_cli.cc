// `safeqp verify` and `safeqp identify` through the built binary
// (SAFEQP_BINARY): exit codes 0 / 1 / 2, JSON output, the model file and the
// HDF5 report, and identification from an HDF5 trace written by `safeqp run`.
#include <hdf5.h>
#include <sys/wait.h>

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/core/actuation.h"
#include "safeqp/ident/model_file.h"

namespace {

using Catch::Matchers::Contains;

bool H5Has(const fs::path& file, const std::string& object) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  const bool ok = H5Lexists(f, object.c_str(), H5P_DEFAULT) > 0;
  H5Fclose(f);
  return ok;
}

}  // namespace

TEST_CASE("cli verify: the Crazyflie model passes, as text and JSON", "[ident]") {
  Sandbox box;
  Result r = box.Run({"verify", SourcePath("scenarios/models/crazyflie.yaml")});
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("Assumption 1: holds"));
  CHECK_THAT(r.out, Contains("peak-to-peak gain"));
  CHECK_THAT(r.out, Contains("H-infinity norm"));
  CHECK_THAT(r.out, Contains("IOS bound, paper (P = I, Q = -(A + A^T))"));
  r = box.Run({"verify", SourcePath("scenarios/models/crazyflie.yaml"), "--json"});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("\"assumption1\":true"));
  CHECK_THAT(r.out, Contains("\"peak_to_peak\":{\"value\":0.6066"));
}

TEST_CASE("cli verify: exit 1 for a model failing Assumption 1, 2 for a bad file", "[ident]") {
  Sandbox box;
  Result r = box.Run({"verify", SourcePath("identification/data/bad/unstable_model.yaml")});
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Contains("NOT Hurwitz"));
  r = box.Run({"verify", SourcePath("scenarios/models/crazyflie.yaml"), "--dc-tolerance", "1e-4"});
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Contains("FAILS"));
  r = box.Run({"verify", SourcePath("identification/data/bad/ragged_model.yaml")});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("ragged_model.yaml:4:5: A[1]"));
  r = box.Run({"verify", "missing.yaml"});
  CHECK(r.code == 2);
}

TEST_CASE("cli identify: writes a loadable model and an HDF5 report", "[ident]") {
  Sandbox box;
  const Result r = box.Run({"identify", SourcePath("identification/data/synthetic_clean.yaml"),
                            "-o", "model.yaml", "--report", "report.h5"});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("model written to model.yaml"));
  safeqp::ident::LinearModelFile m;
  std::vector<safeqp::LoadMessage> errors;
  REQUIRE(safeqp::ident::ReadModelFile((box.work() / "model.yaml").string(), &m, &errors));
  CHECK(m.A.rows() == 8);
  CHECK(ReadText(box.work() / "model.yaml").rfind("# Identified by", 0) == 0);
  CHECK(H5Has(box.work() / "report.h5", "/segments/0/y_hat"));
  CHECK(H5Has(box.work() / "report.h5", "/model/A"));
  const Result run = box.Run({"verify", "model.yaml", "--json"});
  CHECK(run.code == 0);
  const Result bad =
      box.Run({"identify", SourcePath("identification/data/bad/non_numeric.yaml"), "-o", "x.yaml"});
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Contains("non_numeric.txt:19:3"));
  CHECK_FALSE(fs::exists(box.work() / "x.yaml"));
}

TEST_CASE("cli identify: recovers the model from a trace written by safeqp run", "[ident]") {
  // One agent tracking random waypoints through the Crazyflie model; v* is held
  // over each 0.05 s control period and recorded at it, so the log is exact.
  Sandbox box;
  std::ostringstream sc;
  sc << "name: ident_trace\nsafety: {D: 0.2, D_s: 0.3}\nagents:\n  - name: q\n    position: [0, "
        "0]\n"
     << "    command:\n      type: tracking\n      gain: 2\n      reference:\n        type: "
        "waypoints\n"
     << "        points: [";
  unsigned seed = 12345;
  auto rnd = [&] {
    seed = seed * 1103515245u + 12345u;
    return ((seed >> 8) % 2000) / 1000.0 - 1.0;
  };
  for (int k = 0; k <= 24; ++k) {
    sc << (k ? ", " : "") << "{t: " << 0.8 * k << ", position: [" << rnd() << ", " << rnd() << "]}";
  }
  sc << "]\n"
     << "    actuation: {type: linear, model: " << SourcePath("scenarios/models/crazyflie.yaml")
     << "}\n"
     << "filters:\n  - {name: rp, type: rp, delta: 100}\n"
     << "simulation: {dt: 0.001, dt_control: 0.05, duration: 19, record_every: 50}\n";
  std::ofstream(box.work() / "trace.yaml") << sc.str();
  const Result run = box.Run({"run", "trace.yaml", "-o", "trace.h5"});
  INFO(run.out << run.err);
  REQUIRE(run.code == 0);
  std::ofstream(box.work() / "ident.yaml")
      << "data:\n  file: trace.h5\n  inputs: [v_star_x, v_star_y]\n  outputs: [p_x, p_y]\n"
      << "  output_kind: position\n  record: agent\nsplit: {by: time, estimation_fraction: 0.7}\n"
      << "model: {order: 8}\n";
  const Result id = box.Run({"identify", "ident.yaml", "-o", "model.yaml", "--json"});
  INFO(id.out << id.err);
  REQUIRE(id.code == 0);
  safeqp::ident::LinearModelFile m;
  std::vector<safeqp::LoadMessage> errors;
  REQUIRE(safeqp::ident::ReadModelFile((box.work() / "model.yaml").string(), &m, &errors));
  Eigen::MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  const Eigen::VectorXcd t = A.eigenvalues(), e = m.A.eigenvalues();
  for (int i = 0; i < t.size(); ++i) {
    double best = INFINITY;
    for (int j = 0; j < e.size(); ++j)
      best = std::min(best, std::abs(t[i] - e[j]) / std::abs(t[i]));
    CHECK(best < 1e-3);
  }
}
