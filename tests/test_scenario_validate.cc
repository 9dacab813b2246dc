// Scenario::Validate's check of initial positions (core/scenario.h): positions
// that coincide, and agents closer than D to an agent or obstacle, over every
// pair. Validate examines only pairs in nearby cells; these tests compare its
// messages, text and order, with the all-pairs loop it replaced (an
// independent reference written here), on crowds with defects placed across
// cell boundaries, in 2-D and 3-D, and through the loader.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "safeqp/core/scenario.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using safeqp::AgentSpec;
using safeqp::ObstacleSpec;
using safeqp::Problem;
using safeqp::Problems;
using safeqp::Scenario;

/// The position problems of the all-pairs loop: agents first, then obstacles,
/// every pair a < b in that order.
Problems ReferencePositionProblems(const Scenario& s) {
  struct Point {
    std::string path;
    Eigen::VectorXd p;
  };
  std::vector<Point> pts;
  for (size_t i = 0; i < s.agents.size(); ++i) {
    pts.push_back({"agents[" + std::to_string(i) + "].position", s.agents[i].position});
  }
  for (size_t i = 0; i < s.obstacles.size(); ++i) {
    pts.push_back({"obstacles[" + std::to_string(i) + "].position", s.obstacles[i].position});
  }
  Problems out;
  for (size_t a = 0; a < pts.size(); ++a) {
    for (size_t b = a + 1; b < pts.size(); ++b) {
      const double dist = (pts[a].p - pts[b].p).norm();
      const bool both_obstacles = a >= s.agents.size();
      if (dist <= safeqp::kSingularDistance) {
        out.push_back(
            {pts[b].path, "coincides with " + pts[a].path + " (two positions must differ)"});
      } else if (!both_obstacles && dist < s.safety.D) {
        std::ostringstream os;
        os << "is " << dist << " m from " << pts[a].path
           << ", inside the safety distance D = " << s.safety.D
           << " (agents must start at least D from every agent and obstacle)";
        out.push_back({pts[b].path, os.str()});
      }
    }
  }
  return out;
}

// Problems of the pair checks (coinciding, closer than D); the bound on
// coordinates (kMaxCoordinate) is checked on its own.
Problems PositionProblems(const Scenario& s) {
  Problems out;
  for (const Problem& p : s.Validate()) {
    if (p.message.rfind("entries must lie within", 0) == 0) continue;
    if (p.path.size() > 9 && p.path.compare(p.path.size() - 9, 9, ".position") == 0) {
      out.push_back(p);
    }
  }
  return out;
}

void CheckSameAsReference(const Scenario& s) {
  const Problems got = PositionProblems(s);
  const Problems want = ReferencePositionProblems(s);
  REQUIRE(got.size() == want.size());
  for (size_t k = 0; k < got.size(); ++k) {
    INFO("problem " << k);
    CHECK(got[k].path == want[k].path);
    CHECK(got[k].message == want[k].message);
  }
}

Scenario Crowd(int dim, double D) {
  Scenario s;
  s.name = "crowd";
  s.dimension = dim;
  s.safety.D = D;
  s.safety.D_s = 1.2 * D;
  safeqp::FilterParams f;
  f.type = safeqp::FilterType::kRp;
  f.barrier = s.safety;
  s.filters.push_back(f);
  return s;
}

void AddAgent(Scenario* s, const Eigen::VectorXd& p) {
  AgentSpec a;
  a.name = "a" + std::to_string(s->agents.size());
  a.position = p;
  a.command.velocity = Eigen::VectorXd::Zero(s->dimension);
  s->agents.push_back(a);
}

void AddObstacle(Scenario* s, const Eigen::VectorXd& p) {
  ObstacleSpec o;
  o.position = p;
  s->obstacles.push_back(o);
}

}  // namespace

TEST_CASE("A valid crowd has no position problems", "[scenario]") {
  Scenario s = Crowd(2, 0.6);
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) AddAgent(&s, Eigen::Vector2d(0.61 * i - 7.3, 0.61 * j - 11.9));
  }
  CHECK(PositionProblems(s).empty());
}

TEST_CASE("Coinciding and too-close positions in a crowd give the all-pairs messages in order",
          "[scenario]") {
  for (const int dim : {2, 3}) {
    INFO("dimension " << dim);
    const double D = 0.6;
    Scenario s = Crowd(dim, D);
    std::mt19937_64 rng(7);
    const double half = dim == 2 ? 20.0 : 6.0;
    std::uniform_real_distribution<double> u(-half, half);
    // Random points, many of them closer than D to another, some on the
    // boundaries of the cells (multiples of 2 D) and on both sides of zero.
    for (int k = 0; k < 1500; ++k) {
      Eigen::VectorXd p(dim);
      for (int a = 0; a < dim; ++a) p[a] = u(rng);
      if (k % 7 == 0) p[0] = 2 * D * std::round(p[0] / (2 * D));
      AddAgent(&s, p);
    }
    // Exact duplicates: of an early agent at the end, and of a cell corner.
    AddAgent(&s, s.agents[3].position);
    Eigen::VectorXd corner = Eigen::VectorXd::Constant(dim, -2 * D);
    AddAgent(&s, corner);
    AddAgent(&s, corner);
    // Obstacles: one on an agent, one just inside D of another, two closer
    // than D to each other (allowed), two coinciding (not allowed).
    AddObstacle(&s, s.agents[10].position);
    Eigen::VectorXd near = s.agents[20].position;
    near[dim - 1] += 0.999 * D;
    AddObstacle(&s, near);
    Eigen::VectorXd o = Eigen::VectorXd::Constant(dim, 100.0);
    AddObstacle(&s, o);
    o[0] += 0.1;
    AddObstacle(&s, o);
    AddObstacle(&s, o);
    const Problems got = PositionProblems(s);
    CHECK(got.size() > 100);
    CheckSameAsReference(s);
    bool duplicate_reported = false;
    const std::string last = "agents[" + std::to_string(s.agents.size() - 1) + "].position";
    const std::string before = "agents[" + std::to_string(s.agents.size() - 2) + "].position";
    for (const Problem& p : got) {
      duplicate_reported =
          duplicate_reported || (p.path == last && p.message == "coincides with " + before +
                                                                    " (two positions must differ)");
    }
    CHECK(duplicate_reported);
  }
}

TEST_CASE("Positions too far out for cell indices are still compared pairwise", "[scenario]") {
  Scenario s = Crowd(2, 0.6);
  AddAgent(&s, Eigen::Vector2d(3e17, 1.0));
  AddAgent(&s, Eigen::Vector2d(0.0, 0.0));
  AddAgent(&s, Eigen::Vector2d(3e17, 1.0));
  AddAgent(&s, Eigen::Vector2d(0.0, 0.5));
  const Problems got = PositionProblems(s);
  REQUIRE(got.size() == 2);
  CHECK(got[0].path == "agents[2].position");
  CHECK(got[0].message == "coincides with agents[0].position (two positions must differ)");
  CHECK(got[1].path == "agents[3].position");
  CHECK(got[1].message ==
        "is 0.5 m from agents[1].position, inside the safety distance D = 0.6 (agents must "
        "start at least D from every agent and obstacle)");
  CheckSameAsReference(s);
  // And such positions are beyond the documented bound.
  int beyond = 0;
  for (const Problem& p : s.Validate()) {
    if (p.message == "entries must lie within +-1e+06 m (got 3e+17)") ++beyond;
  }
  CHECK(beyond == 2);
}

TEST_CASE("A duplicate position among 10^4 agents is reported at the later agent's line",
          "[scenario]") {
  const int n = 10000;
  std::ostringstream yaml;
  yaml << "name: big\nsafety: {D: 0.2, D_s: 0.4}\nagents:\n";
  for (int k = 0; k < n; ++k) {
    const double x = k % 100, y = k / 100;
    // The last agent repeats the first's position.
    yaml << "  - {name: a" << k << ", position: [" << (k + 1 < n ? x : 0.0) << ", "
         << (k + 1 < n ? y : 0.0) << "], command: {type: constant, velocity: [0, 0]}}\n";
  }
  yaml << "filters:\n  - {type: rp}\n";
  const safeqp::LoadResult r = safeqp::LoadScenarioString(yaml.str(), "big.yaml");
  REQUIRE(r.errors.size() == 1);
  const safeqp::LoadMessage& e = r.errors[0];
  CHECK(e.path == "agents[9999].position");
  CHECK(e.line == 3 + n);
  CHECK(e.ToString() == "big.yaml:" + std::to_string(3 + n) +
                            ":29: agents[9999].position: coincides with agents[0].position "
                            "(two positions must differ)");
}

TEST_CASE("CPU time estimates print two digits in the largest fitting unit", "[scenario]") {
  CHECK(safeqp::ApproxCpuTime(45.0) == "about 45 CPU-seconds");
  CHECK(safeqp::ApproxCpuTime(0.5) == "about 0.5 CPU-seconds");
  CHECK(safeqp::ApproxCpuTime(90.0) == "about 1.5 CPU-minutes");
  CHECK(safeqp::ApproxCpuTime(13000.0) == "about 3.6 CPU-hours");  // 3.61 h
  CHECK(safeqp::ApproxCpuTime(2.5 * 86400.0) == "about 2.5 CPU-days");
  CHECK(safeqp::ApproxCpuTime(1234.0 * 86400.0) == "about 1.2e+03 CPU-days");
}

TEST_CASE("More agents than the limit are refused with estimates of memory and time",
          "[scenario]") {
  Scenario s;
  s.dimension = 3;
  s.simulation.dt = 1e-3;
  s.simulation.dt_control = 2e-3;
  s.simulation.duration = 60.0;  // 30,000 control updates
  AgentSpec a;
  a.position = Eigen::Vector3d(0, 0, 0);
  s.agents.assign(safeqp::kMaxAgents + 1, a);
  const Problems p = s.Validate();
  REQUIRE(p.size() == 1);
  CHECK(p[0].path == "agents");
  INFO(p[0].message);
  CHECK(p[0].message.find("has 10001 agents, more than the limit of 10000") == 0);
  // 10001 * 10000 neighbour rows of 3 doubles: 2.40024 GB.
  CHECK(p[0].message.find("about 2.40024 GB of positions per step") != std::string::npos);
  // 10001 agents * 30,000 updates at 2e-5 CPU-s per agent-step: 6000.6 s = 1.67 h.
  CHECK(p[0].message.find("; about 1.7 CPU-hours per filter for its 30000 control updates at "
                          "about 5e4 agent-steps per CPU-second") != std::string::npos);
  // Without a valid control period the time estimate is left out.
  s.simulation.dt_control = 0.0;
  const Problems q = s.Validate();
  REQUIRE(q.size() == 1);
  CHECK(q[0].message.find("CPU-") == std::string::npos);
  CHECK(q[0].message.back() == ')');
}

TEST_CASE("Each filter's barrier is the scenario's safety; a copy that drifted is a problem",
          "[scenario]") {
  safeqp::LoadResult r =
      safeqp::LoadScenarioFile(std::string(SAFEQP_SOURCE_DIR) + "/scenarios/paper/sec6b.yaml");
  REQUIRE(r.ok());
  Scenario s = r.scenario;
  REQUIRE(s.filters.size() == 2);
  auto errors = [](const Problems& all) {
    Problems e;
    for (const Problem& x : all) {
      if (!x.warning) e.push_back(x);
    }
    return e;
  };
  CHECK(errors(s.Validate()).empty());
  // Safety changed in code after loading, the filters' copies not.
  s.safety.D_s += 0.01;
  const Problems p = errors(s.Validate());
  REQUIRE(p.size() == 2);
  CHECK(p[0].path == "filters[0]");
  CHECK(p[1].path == "filters[1]");
  CHECK(p[0].message.find("its barrier differs from the scenario's safety") == 0);
  for (safeqp::FilterParams& f : s.filters) f.barrier = s.safety;
  CHECK(errors(s.Validate()).empty());
  // SameAs compares every field; NaN equals NaN (a scenario without safety).
  safeqp::BarrierParams a, b;
  CHECK(a.SameAs(b));
  b.alpha_c3 = 1e-9;
  CHECK_FALSE(a.SameAs(b));
  b = a;
  b.mu = safeqp::MuFamily::kExponential;
  CHECK_FALSE(a.SameAs(b));
  b = a;
  b.mu_k = 2.0;
  CHECK_FALSE(a.SameAs(b));
  b = a;
  b.alpha = safeqp::AlphaFamily::kCubic;
  CHECK_FALSE(a.SameAs(b));
  a.D = b.D = std::nan("");
  b.alpha = a.alpha;
  CHECK(a.SameAs(b));
}
