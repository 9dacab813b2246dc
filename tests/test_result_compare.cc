// CompareResultFiles (io/result_compare.h) on small files written here with
// known differences: the count of elements beyond tolerance equals the count
// the definition |a - b| <= abs + rel max(|a|, |b|) gives, per-metric
// tolerances override the default, NaN equals NaN, a missing metric is bad
// input, and the boolean columns of sweep tables are compared.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "safeqp/io/h5_writer.h"
#include "safeqp/io/result_compare.h"
#include "safeqp/io/results_table.h"

namespace {

namespace fs = std::filesystem;
using safeqp::CompareOptions;
using safeqp::CompareReport;
using safeqp::MetricComparison;

std::string TempPath(const std::string& stem) {
  static int counter = 0;
  return (fs::temp_directory_path() /
          (stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".h5"))
      .string();
}

/// A minimal trace-shaped file: scenario `name`, one run group "r" with
/// dataset x and attribute m (and attribute extra when `with_extra`).
void WriteTrace(const std::string& path, const std::string& name, const std::vector<double>& x,
                double m, bool with_extra = false) {
  safeqp::H5Writer w(path);
  w.Attr("/", "scenario_name", name);
  w.Attr("/", "scenario", std::string("name: ") + name);
  w.Attr("/", "runs", std::vector<std::string>{"r"});
  w.Group("/r");
  w.Write("/r/x", {x.size()}, x.data());
  w.Attr("/r", "m", m);
  if (with_extra) w.Attr("/r", "extra", 1.0);
  REQUIRE(w.Commit());
}

const MetricComparison* Find(const CompareReport& r, const std::string& where,
                             const std::string& metric) {
  for (const MetricComparison& m : r.metrics) {
    if (m.where == where && m.metric == metric) return &m;
  }
  return nullptr;
}

}  // namespace

TEST_CASE("compare counts exactly the elements beyond abs + rel max(|a|, |b|)", "[compare]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> value(0.0, 10.0), noise(0.0, 1e-5);
  std::vector<double> a(500), b(500);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = value(rng);
    b[i] = a[i] + noise(rng);
  }
  a[7] = b[7] = std::numeric_limits<double>::quiet_NaN();  // NaN equals NaN
  const std::string pa = TempPath("safeqp_cmp_a"), pb = TempPath("safeqp_cmp_b");
  WriteTrace(pa, "s", a, 1.0);
  WriteTrace(pb, "s", b, 1.0 + 1e-3);
  for (const auto& [abs, rel] :
       {std::pair{1e-9, 1e-6}, std::pair{1e-5, 0.0}, std::pair{0.0, 1e-6}, std::pair{1.0, 0.0}}) {
    CompareOptions o;
    o.tolerance = {abs, rel};
    CompareReport r;
    std::string error;
    REQUIRE(safeqp::CompareResultFiles(pa, pb, o, &r, &error));
    long expected = 0;
    double max_abs = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::isnan(a[i])) continue;
      const double d = std::fabs(a[i] - b[i]);
      max_abs = std::max(max_abs, d);
      expected += d > abs + rel * std::max(std::fabs(a[i]), std::fabs(b[i]));
    }
    const MetricComparison* x = Find(r, "/r", "x");
    REQUIRE(x != nullptr);
    CAPTURE(abs, rel);
    CHECK(x->elements == 500);
    CHECK(x->beyond == expected);
    CHECK(x->max_abs == max_abs);
    CHECK(r.differs() == (expected > 0 || Find(r, "/r", "m")->differs()));
    // m differs by 1e-3: beyond unless the tolerance admits it.
    CHECK(Find(r, "/r", "m")->differs() == (1e-3 > abs + rel * (1 + 1e-3)));
  }
  // A per-metric tolerance overrides the default for that metric only.
  CompareOptions o;
  std::string error;
  REQUIRE(safeqp::ParseToleranceOption("r/m=0.01,0", &o, &error));
  REQUIRE(safeqp::ParseToleranceOption("x=1,0", &o, &error));
  CompareReport r;
  REQUIRE(safeqp::CompareResultFiles(pa, pb, o, &r, &error));
  CHECK_FALSE(r.differs());
  CHECK(Find(r, "/r", "m")->tolerance.abs == 0.01);
  // The file compared with itself agrees.
  CompareReport same;
  REQUIRE(safeqp::CompareResultFiles(pa, pa, CompareOptions(), &same, &error));
  CHECK_FALSE(same.differs());
  fs::remove(pa);
  fs::remove(pb);
}

TEST_CASE("compare reports a missing metric, another scenario and another shape", "[compare]") {
  const std::string pa = TempPath("safeqp_cmp_a"), pb = TempPath("safeqp_cmp_b"),
                    pc = TempPath("safeqp_cmp_c"), pd = TempPath("safeqp_cmp_d");
  WriteTrace(pa, "s", {1, 2, 3}, 1.0);
  WriteTrace(pb, "s", {1, 2, 3}, 1.0, true);
  WriteTrace(pc, "other", {1, 2, 3}, 1.0);
  WriteTrace(pd, "s", {1, 2, 3, 4}, 1.0);
  CompareReport r;
  std::string error;
  CHECK_FALSE(safeqp::CompareResultFiles(pa, pb, CompareOptions(), &r, &error));
  CHECK_THAT(error, Catch::Matchers::Contains("/r@extra"));
  CHECK_FALSE(safeqp::CompareResultFiles(pa, pc, CompareOptions(), &r, &error));
  CHECK_THAT(error, Catch::Matchers::Contains("different scenarios"));
  // Another length is a difference (of that metric), not bad input.
  REQUIRE(safeqp::CompareResultFiles(pa, pd, CompareOptions(), &r, &error));
  CHECK(r.differs());
  CHECK_THAT(Find(r, "/r", "x")->note, Catch::Matchers::Contains("shape (3) vs (4)"));
  for (const std::string& p : {pa, pb, pc, pd}) fs::remove(p);
}

TEST_CASE("compare sees a changed boolean column of a sweep table", "[compare]") {
  safeqp::SweepHeader h;
  h.fingerprint = "0123456789abcdef";
  h.filters = {"rp"};
  h.base_text = "name: s\n";
  h.runs_total = 3;
  std::vector<safeqp::RunRecord> ra(3);
  for (long k = 0; k < 3; ++k) {
    ra[k].run = ra[k].point = k;
    ra[k].numbers = {{"collision", 0.0}, {"min_distance", 1.0 + k}};
  }
  std::vector<safeqp::RunRecord> rb = ra;
  rb[2].numbers[0].second = 1.0;  // A collision in the last run only.
  const std::string a = TempPath("bool_a"), b = TempPath("bool_b");
  std::string error;
  REQUIRE(safeqp::WriteResults(a, h, ra, true, &error));
  REQUIRE(safeqp::WriteResults(b, h, rb, true, &error));
  CompareReport report;
  REQUIRE(safeqp::CompareResultFiles(a, b, CompareOptions(), &report, &error));
  const MetricComparison* m = Find(report, "/results", "collision");
  REQUIRE(m != nullptr);
  CHECK(m->elements == 3);
  CHECK(m->beyond == 1);
  CHECK(m->worst == 2);
  CHECK(m->a == 0);
  CHECK(m->b == 1);
  const MetricComparison* d = Find(report, "/results", "min_distance");
  REQUIRE(d != nullptr);
  CHECK(d->beyond == 0);
  CompareReport same;
  REQUIRE(safeqp::CompareResultFiles(a, a, CompareOptions(), &same, &error));
  CHECK_FALSE(same.differs());
  fs::remove(a);
  fs::remove(b);
}
