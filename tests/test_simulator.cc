// The simulator (core/simulator.h): its step order, the two-phase snapshot, the
// order of convergence of its discretisation, every metric of SPEC section 6
// recomputed here from a MemorySink trace, its outcomes (non-finite state,
// interruption, sink failure), reproducibility, and the paper's claims of
// Sec. VI-B and VI-C (SPEC section 5) as properties.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/core/command.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Eigen::VectorXd;
using safeqp::ActuationModel;
using safeqp::CommandSpec;
using safeqp::FilterParams;
using safeqp::FilterStatus;
using safeqp::FilterType;
using safeqp::MemorySink;
using safeqp::RunSummary;
using safeqp::SafetyFilter;
using safeqp::SimAgent;
using safeqp::SimulationConfig;
using safeqp::SimWorld;

constexpr double kPi = 3.14159265358979323846;

VectorXd V2(double x, double y) { return (VectorXd(2) << x, y).finished(); }

CommandSpec Constant(double vx, double vy) {
  CommandSpec c;
  c.velocity = V2(vx, vy);
  return c;
}

CommandSpec CircleCommand(double radius, double period, double gain) {
  CommandSpec c;
  c.type = CommandSpec::Type::kTracking;
  c.reference = CommandSpec::Reference::kCircle;
  c.center = V2(0.0, 0.0);
  c.radius = radius;
  c.period = period;
  c.gain = gain;
  return c;
}

std::shared_ptr<const ActuationModel> Ideal() { return safeqp::MakeIdealModel(2); }
std::shared_ptr<const ActuationModel> FirstOrder(double tau) {
  return safeqp::MakeFirstOrderModel(VectorXd::Constant(2, tau));
}
std::shared_ptr<const ActuationModel> Crazyflie() {
  Eigen::MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  return safeqp::MakeLinearModel(A, B, C);
}

SimAgent Agent(const std::string& name, std::shared_ptr<const ActuationModel> model,
               const VectorXd& p0, const CommandSpec& command) {
  SimAgent a;
  a.name = name;
  a.model = std::move(model);
  a.p0 = p0;
  a.z0 = VectorXd::Zero(a.model->state_dim());
  a.command = command;
  return a;
}

void AddObstacle(SimWorld* w, const std::string& name, double x, double y) {
  w->obstacle_names.push_back(name);
  w->obstacles.push_back(x);
  w->obstacles.push_back(y);
}

FilterParams Params(FilterType type, double D, double D_s, double alpha_c) {
  FilterParams p;
  p.name = safeqp::ToString(type);
  p.type = type;
  p.barrier.D = D;
  p.barrier.D_s = D_s;
  p.barrier.alpha_c = alpha_c;
  return p;
}

std::unique_ptr<SafetyFilter> Make(const FilterParams& p) {
  auto f = SafetyFilter::Create(p, 2);
  REQUIRE(f != nullptr);
  return f;
}

SimulationConfig Config(double dt, double dt_control, double duration) {
  SimulationConfig c;
  c.dt = dt;
  c.dt_control = dt_control;
  c.duration = duration;
  REQUIRE(c.Validate().empty());
  return c;
}

// Trace accessors (agent-major per frame).
struct Trace {
  const MemorySink& s;
  int na() const { return s.info.num_agents; }
  int n() const { return s.info.dim; }
  size_t frames() const { return s.t.size(); }
  const double* p(size_t f, int i) const { return &s.p[(f * na() + i) * n()]; }
  const double* v(size_t f, int i) const { return &s.v[(f * na() + i) * n()]; }
  const double* vs(size_t f, int i) const { return &s.v_star[(f * na() + i) * n()]; }
  const double* vc(size_t f, int i) const { return &s.v_c[(f * na() + i) * n()]; }
  int status(size_t f, int i) const { return s.status[f * na() + i]; }
};

double Dist(const double* a, const double* b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }
double Norm(const double* a) { return std::hypot(a[0], a[1]); }

// Smallest pair distance of frame f (agents with agents and with obstacles).
double FrameMin(const Trace& tr, const SimWorld& w, size_t f) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < tr.na(); ++i) {
    for (int j = i + 1; j < tr.na(); ++j) best = std::min(best, Dist(tr.p(f, i), tr.p(f, j)));
    for (int o = 0; o < w.num_obstacles(); ++o)
      best = std::min(best, Dist(tr.p(f, i), &w.obstacles[2 * o]));
  }
  return best;
}

bool AllEqual(const MemorySink& a, const MemorySink& b) {
  return a.t == b.t && a.p == b.p && a.v == b.v && a.v_star == b.v_star && a.v_c == b.v_c &&
         a.d == b.d && a.z == b.z && a.status == b.status && a.active == b.active &&
         a.min_distance == b.min_distance;
}

// Position of agent i at the end of a run.
VectorXd FinalPosition(const MemorySink& s, int i) {
  const Trace tr{s};
  return V2(tr.p(tr.frames() - 1, i)[0], tr.p(tr.frames() - 1, i)[1]);
}

}  // namespace

// ---------------------------------------------------------------------------
// Configuration.

TEST_CASE("SimulationConfig::Validate reports bad timing", "[sim][simulator]") {
  SimulationConfig c;
  CHECK(c.Validate().empty());
  CHECK(c.Steps() == 12000);
  CHECK(c.ControlStride() == 1);
  c.dt_control = 0.01;
  CHECK(c.Validate().empty());
  CHECK(c.ControlStride() == 10);
  c.dt_control = 0.0025;
  const auto ps = c.Validate();
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].path == "dt_control");
  c.dt_control = 0.0005;
  CHECK(c.Validate().size() == 1);
  c = SimulationConfig();
  c.dt = 0.0;
  c.duration = -1.0;
  c.record_every = 0;
  const auto ps2 = c.Validate();
  auto has = [&](const char* path) {
    return std::any_of(ps2.begin(), ps2.end(),
                       [&](const safeqp::Problem& p) { return p.path == path; });
  };
  CHECK(has("dt"));
  CHECK(has("duration"));
  CHECK(has("record_every"));
}

// ---------------------------------------------------------------------------
// Step order.

TEST_CASE("Ideal agent under a constant command moves exactly as p0 + v^c t", "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("a1", Ideal(), V2(0.25, -1.0), Constant(0.5, -0.25)));
  AddObstacle(&w, "far", 50.0, 50.0);
  for (FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    CAPTURE(safeqp::ToString(type));
    auto filter = Make(Params(type, 0.6, 0.65, 0.75));
    SECTION(std::string("binary-exact step, ") + safeqp::ToString(type)) {
      MemorySink sink;
      const SimulationConfig cfg = Config(1.0 / 64, 1.0 / 64, 2.0);
      const RunSummary s = safeqp::Simulate(w, *filter, cfg, &sink);
      CHECK(s.status == safeqp::RunStatus::kCompleted);
      CHECK(s.steps == 128);
      CHECK(s.end_time == 2.0);
      const Trace tr{sink};
      REQUIRE(tr.frames() == 129);
      for (size_t f = 0; f < tr.frames(); ++f) {
        const double t = f / 64.0;
        CHECK(sink.t[f] == t);
        CHECK(tr.p(f, 0)[0] == 0.25 + 0.5 * t);
        CHECK(tr.p(f, 0)[1] == -1.0 - 0.25 * t);
        CHECK(tr.vs(f, 0)[0] == 0.5);
        CHECK(tr.vs(f, 0)[1] == -0.25);
        CHECK(tr.v(f, 0)[0] == 0.5);
        CHECK(tr.vc(f, 0)[1] == -0.25);
      }
      // min_distance to the far obstacle, computed here.
      CHECK(s.min_distance == Approx(std::hypot(50.0 - 1.25, 50.0 + 1.5)).epsilon(1e-15));
      CHECK(s.min_distance_time == 2.0);
      CHECK(s.min_distance_pair == "a1-obstacle far");
      CHECK(!s.collision);
      CHECK(std::isnan(s.first_collision_time));
      CHECK(s.max_vstar_rate == 0.0);
      CHECK(s.max_tracking_error == 0.0);
      CHECK(s.mean_command_deviation == 0.0);
      CHECK(s.qp_evaluations == 128);
    }
  }
  SECTION("dt = 1e-3") {
    auto filter = Make(Params(FilterType::kRp, 0.6, 0.65, 0.75));
    MemorySink sink;
    safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 3.0), &sink);
    const Trace tr{sink};
    REQUIRE(tr.frames() == 3001);
    double worst = 0.0;
    for (size_t f = 0; f < tr.frames(); ++f) {
      worst = std::max(worst, std::fabs(tr.p(f, 0)[0] - (0.25 + 0.5 * sink.t[f])));
      worst = std::max(worst, std::fabs(tr.p(f, 0)[1] - (-1.0 - 0.25 * sink.t[f])));
    }
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("Without neighbours every filter passes the command through", "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("solo", Ideal(), V2(0.0, 0.0), Constant(1.0, 2.0)));
  for (FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    auto filter = Make(Params(type, 0.6, 0.65, 0.75));
    MemorySink sink;
    const RunSummary s = safeqp::Simulate(w, *filter, Config(0.01, 0.01, 1.0), &sink);
    CAPTURE(safeqp::ToString(type));
    CHECK(s.status == safeqp::RunStatus::kCompleted);
    CHECK(std::isnan(s.min_distance));  // no pair at all
    CHECK(!s.collision);
    CHECK(FinalPosition(sink, 0)[0] == Approx(1.0).epsilon(1e-14));
    CHECK(FinalPosition(sink, 0)[1] == Approx(2.0).epsilon(1e-14));
  }
}

TEST_CASE("v* is held between control updates and moves the agent by ZOH", "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("a1", Ideal(), V2(-1.5, 0.05), Constant(1.0, 0.0)));
  AddObstacle(&w, "o", 0.0, 0.0);
  const FilterParams fp = Params(FilterType::kRp, 0.6, 0.65, 0.75);
  auto filter = Make(fp);
  const double dt = 1e-3;
  const SimulationConfig cfg = Config(dt, 10 * dt, 3.0);
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, cfg, &sink);
  REQUIRE(s.status == safeqp::RunStatus::kCompleted);
  const Trace tr{sink};
  REQUIRE(tr.frames() == 3001);
  int changes_at_updates = 0;
  for (size_t f = 1; f < tr.frames(); ++f) {
    const bool update = f % 10 == 0 && f < tr.frames() - 1;
    const bool same = tr.vs(f, 0)[0] == tr.vs(f - 1, 0)[0] && tr.vs(f, 0)[1] == tr.vs(f - 1, 0)[1];
    const bool same_c =
        tr.vc(f, 0)[0] == tr.vc(f - 1, 0)[0] && tr.vc(f, 0)[1] == tr.vc(f - 1, 0)[1];
    CAPTURE(f);
    if (!update) {
      CHECK(same);
      CHECK(same_c);
    } else if (!same) {
      ++changes_at_updates;
    }
  }
  CHECK(changes_at_updates > 100);  // the filter is active near the obstacle
  // The v* recorded at t_k moves the agent from t_k to t_{k+1} (ideal: exact ZOH).
  double worst = 0.0;
  for (size_t f = 0; f + 1 < tr.frames(); ++f) {
    for (int a = 0; a < 2; ++a) {
      worst = std::max(worst, std::fabs(tr.p(f + 1, 0)[a] - tr.p(f, 0)[a] - dt * tr.vs(f, 0)[a]));
    }
  }
  CHECK(worst < 1e-15);
  // At each update v* is the filter's answer for the position at t_k.
  safeqp::FilterWorkspace ws(1, 0);
  double worst_vs = 0.0;
  for (size_t f = 0; f + 1 < tr.frames(); f += 10) {
    safeqp::FilterState st;
    safeqp::FilterResult r;
    filter->Evaluate(tr.p(f, 0), w.obstacles.data(), 1, tr.vc(f, 0), &st, &ws, &r);
    worst_vs = std::max({worst_vs, std::fabs(r.v_star[0] - tr.vs(f, 0)[0]),
                         std::fabs(r.v_star[1] - tr.vs(f, 0)[1])});
    CHECK(sink.d[f] == Approx(r.d).margin(1e-9));
  }
  CHECK(worst_vs < 1e-12);
  CHECK(s.qp_evaluations == 300);
}

TEST_CASE("Two agents approaching symmetrically stay mirror-symmetric", "[sim][simulator]") {
  // A symmetry of the world that swaps the two agents maps agent 1's problem onto
  // agent 2's: with a two-phase step (every v* from the same snapshot) the
  // trajectories are mirror images. RP is equivariant under every isometry;
  // RPRF's odd polygon A^r only under the reflection y -> -y (its rows are
  // symmetric about the x-axis, not about the origin).
  struct Case {
    const char* name;
    FilterType type;
    VectorXd p1, v1;
    double sx, sy;  // mirror: p2 = (sx p1x, sy p1y)
    double tol;
  };
  const Case cases[] = {
      {"RP, head-on, point symmetry", FilterType::kRp, V2(-1.0, 0.05), V2(1.0, 0.0), -1, -1, 1e-12},
      {"RP, converging, reflection", FilterType::kRp, V2(-1.0, 0.6), V2(1.0, -0.6), 1, -1, 1e-12},
      {"RPRF, converging, reflection", FilterType::kRprf, V2(-1.0, 0.6), V2(1.0, -0.6), 1, -1,
       1e-9},
  };
  for (const Case& c : cases) {
    for (bool lag : {false, true}) {
      CAPTURE(c.name, lag);
      SimWorld w;
      w.D = 0.2;
      auto model = lag ? FirstOrder(0.2) : Ideal();
      w.agents.push_back(Agent("a1", model, c.p1, Constant(c.v1[0], c.v1[1])));
      w.agents.push_back(Agent("a2", model, V2(c.sx * c.p1[0], c.sy * c.p1[1]),
                               Constant(c.sx * c.v1[0], c.sy * c.v1[1])));
      FilterParams fp = Params(c.type, 0.2, 0.3, 0.3);
      fp.c_P = 1.0;
      auto filter = Make(fp);
      MemorySink sink;
      const RunSummary s = safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 3.0), &sink);
      REQUIRE(s.status == safeqp::RunStatus::kCompleted);
      const Trace tr{sink};
      double worst = 0.0, min_gap = 1e9;
      for (size_t f = 0; f < tr.frames(); ++f) {
        worst = std::max({worst, std::fabs(c.sx * tr.p(f, 0)[0] - tr.p(f, 1)[0]),
                          std::fabs(c.sy * tr.p(f, 0)[1] - tr.p(f, 1)[1])});
        min_gap = std::min(min_gap, Dist(tr.p(f, 0), tr.p(f, 1)));
        CHECK(tr.status(f, 0) == tr.status(f, 1));
      }
      CHECK(worst <= c.tol);
      CHECK(min_gap < 0.5);  // they did interact
      CHECK(min_gap >= 0.2);

      // Listing the agents the other way round changes nothing.
      SimWorld swapped = w;
      std::swap(swapped.agents[0], swapped.agents[1]);
      MemorySink sink2;
      safeqp::Simulate(swapped, *filter, Config(1e-3, 1e-3, 3.0), &sink2);
      const Trace tr2{sink2};
      REQUIRE(tr2.frames() == tr.frames());
      bool identical = true;
      for (size_t f = 0; f < tr.frames(); ++f) {
        for (int a = 0; a < 2; ++a) {
          identical =
              identical && tr.p(f, 0)[a] == tr2.p(f, 1)[a] && tr.p(f, 1)[a] == tr2.p(f, 0)[a];
        }
      }
      CHECK(identical);
    }
  }
}

TEST_CASE("Three agents: the order in which they are listed does not matter", "[sim][simulator]") {
  SimWorld w;
  w.D = 0.2;
  w.agents.push_back(Agent("a", FirstOrder(0.2), V2(-1.0, 0.0), Constant(0.8, 0.05)));
  w.agents.push_back(Agent("b", FirstOrder(0.25), V2(1.0, 0.1), Constant(-0.8, 0.0)));
  w.agents.push_back(Agent("c", FirstOrder(0.3), V2(0.1, -1.0), Constant(0.0, 0.8)));
  AddObstacle(&w, "o", 0.0, 1.2);
  FilterParams fp = Params(FilterType::kRprf, 0.2, 0.3, 0.3);
  fp.c_P = 1.0;
  auto filter = Make(fp);
  const SimulationConfig cfg = Config(1e-3, 1e-3, 3.0);
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, cfg, &sink);
  REQUIRE(s.status == safeqp::RunStatus::kCompleted);
  SimWorld perm = w;
  perm.agents = {w.agents[2], w.agents[0], w.agents[1]};  // new index q holds old agent order[q]
  const int order[3] = {2, 0, 1};
  MemorySink sink2;
  const RunSummary s2 = safeqp::Simulate(perm, *filter, cfg, &sink2);
  const Trace tr{sink}, tr2{sink2};
  double worst = 0.0;
  for (size_t f = 0; f < tr.frames(); ++f) {
    for (int q = 0; q < 3; ++q) {
      worst = std::max({worst, std::fabs(tr2.p(f, q)[0] - tr.p(f, order[q])[0]),
                        std::fabs(tr2.p(f, q)[1] - tr.p(f, order[q])[1])});
    }
  }
  // The QP rows come in another order, so agreement is to rounding, not bits.
  CHECK(worst < 1e-9);
  CHECK(s.min_distance == Approx(s2.min_distance).margin(1e-9));
  CHECK(s.min_distance < 0.6);  // the agents did interact
}

// ---------------------------------------------------------------------------
// Order of convergence.

namespace {

// Position of agent 0 at the end of runs with dt = dt0 / 2^r, r = 0..3.
std::vector<VectorXd> Refinements(const SimWorld& w, const SafetyFilter& f, double dt0,
                                  bool fixed_control, double duration) {
  std::vector<VectorXd> out;
  for (int r = 0; r < 4; ++r) {
    const double dt = dt0 / (1 << r);
    const SimulationConfig cfg = Config(dt, fixed_control ? dt0 : dt, duration);
    MemorySink sink;
    const RunSummary s = safeqp::Simulate(w, f, cfg, &sink);
    REQUIRE(s.status == safeqp::RunStatus::kCompleted);
    REQUIRE(sink.t.back() == Approx(duration).epsilon(1e-12));
    out.push_back(FinalPosition(sink, 0));
  }
  return out;
}

std::vector<double> Ratios(const std::vector<VectorXd>& x) {
  std::vector<double> diffs, ratios;
  for (size_t i = 1; i < x.size(); ++i) diffs.push_back((x[i] - x[i - 1]).norm());
  for (size_t i = 1; i < diffs.size(); ++i) ratios.push_back(diffs[i - 1] / diffs[i]);
  return ratios;
}

}  // namespace

TEST_CASE("Sampled-data control with exact ZOH converges at first order in dt",
          "[sim][simulator]") {
  // dt_control = dt: the only discretisation error is holding v* for a step.
  SECTION("tracking a circle, no obstacle") {
    SimWorld w;
    w.agents.push_back(Agent("a", FirstOrder(0.3), V2(1.5, 0.2), CircleCommand(1.0, 4.0, 1.5)));
    auto filter = Make(Params(FilterType::kRprf, 0.6, 0.65, 0.75));
    const auto r = Ratios(Refinements(w, *filter, 0.01, false, 2.0));
    for (double q : r) {
      CAPTURE(q);
      CHECK(q > 1.6);
      CHECK(q < 2.5);
    }
  }
  SECTION("RPRF steering past an obstacle") {
    SimWorld w;
    w.agents.push_back(Agent("a", FirstOrder(0.2), V2(-2.0, 0.3), Constant(1.0, 0.0)));
    AddObstacle(&w, "o", 0.0, 0.0);
    auto filter = Make(Params(FilterType::kRprf, 0.6, 0.65, 0.75));
    // The filter is active: the agent is deflected.
    MemorySink sink;
    const RunSummary s = safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 3.0), &sink);
    REQUIRE(s.status_counts[static_cast<int>(FilterStatus::kBraking)] == 0);
    REQUIRE(s.mean_command_deviation > 0.05);
    const auto r = Ratios(Refinements(w, *filter, 0.004, false, 3.0));
    for (double q : r) {
      CAPTURE(q);
      CHECK(q > 1.6);
      CHECK(q < 2.5);
    }
  }
}

TEST_CASE("RK4 actuation with a fixed control period converges at fourth order",
          "[sim][simulator]") {
  // dt_control fixed, dt halved: v* is piecewise constant on the same grid, so the
  // error is RK4's. vmax clips the commanded speed; amax never binds.
  const auto lag = std::shared_ptr<const ActuationModel>(safeqp::MakeSaturatedLagModel(
      VectorXd::Constant(2, 0.3), VectorXd::Constant(2, 1.2), VectorXd::Constant(2, 100.0)));
  SECTION("tracking a circle faster than vmax") {
    SimWorld w;
    w.agents.push_back(Agent("a", lag, V2(1.5, -0.5), CircleCommand(1.0, 3.0, 1.5)));
    auto filter = Make(Params(FilterType::kRprf, 0.6, 0.65, 0.75));
    const auto r = Ratios(Refinements(w, *filter, 0.05, true, 3.0));
    for (double q : r) {
      CAPTURE(q);
      CHECK(q > 8.0);
    }
  }
  SECTION("RPRF steering past an obstacle") {
    SimWorld w;
    w.agents.push_back(Agent("a", lag, V2(-2.0, 0.3), Constant(1.0, 0.0)));
    AddObstacle(&w, "o", 0.0, 0.0);
    auto filter = Make(Params(FilterType::kRprf, 0.6, 0.65, 0.75));
    const auto r = Ratios(Refinements(w, *filter, 0.02, true, 3.0));
    for (double q : r) {
      CAPTURE(q);
      CHECK(q > 8.0);
    }
  }
}

// ---------------------------------------------------------------------------
// Metrics recomputed from the trace.

TEST_CASE("Distance metrics equal the minimum over recorded frames", "[sim][simulator][metrics]") {
  SimWorld w;
  w.agents.push_back(Agent("a", Ideal(), V2(-1.0, 0.02), Constant(1.0, 0.0)));
  w.agents.push_back(Agent("b", Ideal(), V2(1.0, 0.0), Constant(-1.0, 0.1)));
  AddObstacle(&w, "o1", 0.1, 0.8);
  AddObstacle(&w, "o2", 0.2, -0.9);
  FilterParams fp = Params(FilterType::kRp, 0.2, 0.3, 0.3);
  auto filter = Make(fp);
  const SimulationConfig cfg = Config(1e-3, 1e-3, 3.0);
  MemorySink sink;
  // A collision threshold above the filter's D, so the run "collides".
  w.D = 0.35;
  const RunSummary s = safeqp::Simulate(w, *filter, cfg, &sink);
  const Trace tr{sink};
  REQUIRE(tr.frames() == 3001);
  double best = std::numeric_limits<double>::infinity(), best_t = 0;
  double first_collision = std::numeric_limits<double>::quiet_NaN();
  for (size_t f = 0; f < tr.frames(); ++f) {
    const double m = FrameMin(tr, w, f);
    CHECK(sink.min_distance[f] == Approx(m).epsilon(1e-14));
    if (m < best) best = m, best_t = sink.t[f];
    if (m < w.D && std::isnan(first_collision)) first_collision = sink.t[f];
  }
  CHECK(s.min_distance == Approx(best).epsilon(1e-14));
  CHECK(s.min_distance_time == best_t);
  CHECK(s.min_distance_pair == "a-b");
  CHECK(best < 0.35);
  CHECK(best > 0.2);
  CHECK(s.collision);
  CHECK(s.first_collision_time == first_collision);
  CHECK(s.collision_pair == "a-b");

  // With the filter's own D there is no collision.
  w.D = 0.2;
  const RunSummary s2 = safeqp::Simulate(w, *filter, cfg, nullptr);
  CHECK(!s2.collision);
  CHECK(std::isnan(s2.first_collision_time));
  CHECK(s2.collision_pair.empty());
  CHECK(s2.min_distance == s.min_distance);
}

TEST_CASE("v* and tracking metrics equal their definitions on the trace",
          "[sim][simulator][metrics]") {
  SimWorld w;
  w.D = 0.2;
  w.agents.push_back(Agent("a", FirstOrder(0.2), V2(-1.0, 0.02), Constant(1.0, 0.0)));
  w.agents.push_back(Agent("b", FirstOrder(0.3), V2(1.0, 0.0), Constant(-1.0, 0.1)));
  w.agents.push_back(Agent("c", Crazyflie(), V2(0.0, -1.2), CircleCommand(1.2, 6.0, 1.0)));
  AddObstacle(&w, "o1", 0.1, 0.8);
  const int stride = 5;
  const double dt = 1e-3;
  for (FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    CAPTURE(safeqp::ToString(type));
    FilterParams fp = Params(type, 0.2, 0.3, 0.3);
    fp.c_P = 1.0;
    auto filter = Make(fp);
    MemorySink sink;
    const RunSummary s = safeqp::Simulate(w, *filter, Config(dt, stride * dt, 4.0), &sink);
    REQUIRE(s.status == safeqp::RunStatus::kCompleted);
    const Trace tr{sink};
    const size_t N = tr.frames() - 1;
    REQUIRE(N == 4000);
    std::vector<double> rate(3, 0.0), tv(3, 0.0), stall(3, 0.0);
    std::vector<double> braking(3, std::numeric_limits<double>::quiet_NaN());
    double track = 0.0, dev = 0.0;
    long updates = 0;
    std::array<long, safeqp::kNumFilterStatuses> status_sum{};
    for (size_t f = 0; f < N; f += stride) {
      ++updates;
      for (int i = 0; i < 3; ++i) {
        if (f > 0) {
          const double jump = std::hypot(tr.vs(f, i)[0] - tr.vs(f - stride, i)[0],
                                         tr.vs(f, i)[1] - tr.vs(f - stride, i)[1]);
          tv[i] += jump;
          rate[i] = std::max(rate[i], jump / (stride * dt));
        }
        dev += std::hypot(tr.vs(f, i)[0] - tr.vc(f, i)[0], tr.vs(f, i)[1] - tr.vc(f, i)[1]);
        if (Norm(tr.vc(f, i)) > 0 && Norm(tr.vs(f, i)) < 0.05 * Norm(tr.vc(f, i)))
          stall[i] += stride * dt;
        ++status_sum[tr.status(f, i)];
        if (tr.status(f, i) == static_cast<int>(FilterStatus::kBraking) && std::isnan(braking[i])) {
          braking[i] = sink.t[f];
        }
      }
    }
    for (size_t f = 0; f <= N; ++f) {
      for (int i = 0; i < 3; ++i) {
        track = std::max(
            track, std::hypot(tr.v(f, i)[0] - tr.vs(f, i)[0], tr.v(f, i)[1] - tr.vs(f, i)[1]));
      }
    }
    CHECK(updates == 800);
    CHECK(s.qp_evaluations == 3 * updates);
    CHECK(s.dt_control == Approx(stride * dt).epsilon(1e-15));
    for (int i = 0; i < 3; ++i) {
      CAPTURE(i);
      CHECK(s.agent_max_vstar_rate[i] == Approx(rate[i]).epsilon(1e-12));
      CHECK(s.vstar_total_variation[i] == Approx(tv[i]).epsilon(1e-12));
      CHECK(s.stall_time[i] == Approx(stall[i]).margin(1e-12));
      if (std::isnan(braking[i])) {
        CHECK(std::isnan(s.braking_time[i]));
      } else {
        CHECK(s.braking_time[i] == braking[i]);
      }
      CHECK(std::isnan(s.time_to_goal[i]));
      CHECK(rate[i] > 0.0);
    }
    CHECK(s.max_vstar_rate == Approx(*std::max_element(rate.begin(), rate.end())).epsilon(1e-12));
    CHECK(s.max_tracking_error == Approx(track).epsilon(1e-12));
    CHECK(track > 0.1);  // the lags do lag
    CHECK(s.mean_command_deviation == Approx(dev / (3 * updates)).epsilon(1e-12));
    for (int k = 0; k < safeqp::kNumFilterStatuses; ++k) CHECK(s.status_counts[k] == status_sum[k]);
  }
}

TEST_CASE("RPRF braking: status 2 latches v* = 0 and the braking time is reported",
          "[sim][simulator][metrics]") {
  // An agent driven by its command straight at an obstacle. A slow lag makes it
  // overshoot into the region where, with a small c_P, the reshaped feasible set
  // is {0} (for one neighbour: when a^s_j > c_P / delta roughly).
  const double tau = 0.6;
  SimWorld w;
  w.agents.push_back(Agent("a", FirstOrder(tau), V2(-2.0, 0.0), Constant(1.0, 0.0)));
  AddObstacle(&w, "ahead", 0.0, 0.0);
  FilterParams fp = Params(FilterType::kRprf, 0.6, 0.65, 0.75);
  fp.c_P = 0.05;
  auto filter = Make(fp);
  const double dt = 1e-3;
  const int stride = 2;
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, Config(dt, stride * dt, 8.0), &sink);
  REQUIRE(s.status == safeqp::RunStatus::kCompleted);
  const Trace tr{sink};
  size_t first = tr.frames();
  for (size_t f = 0; f < tr.frames(); ++f) {
    if (tr.status(f, 0) == static_cast<int>(FilterStatus::kBraking)) {
      first = f;
      break;
    }
  }
  REQUIRE(first < tr.frames());
  CHECK(first % stride == 0);
  CHECK(s.braking_time[0] == sink.t[first]);
  // From then on: v* = 0, d = 0, status braking, and the lag's velocity decays
  // as v(t_b) exp(-(t - t_b) / tau).
  const double vb[2] = {tr.v(first, 0)[0], tr.v(first, 0)[1]};
  for (size_t f = first; f < tr.frames(); ++f) {
    CHECK(tr.status(f, 0) == static_cast<int>(FilterStatus::kBraking));
    CHECK(tr.vs(f, 0)[0] == 0.0);
    CHECK(tr.vs(f, 0)[1] == 0.0);
    CHECK(sink.d[f] == 0.0);
    const double e = std::exp(-(sink.t[f] - sink.t[first]) / tau);
    CHECK(tr.v(f, 0)[0] == Approx(vb[0] * e).margin(1e-13));
    CHECK(tr.v(f, 0)[1] == Approx(vb[1] * e).margin(1e-13));
  }
  // Before: d > 0, and the distance to the obstacle did drop below D_s.
  for (size_t f = 0; f < first; ++f) CHECK(sink.d[f] > 0.0);
  CHECK(s.min_distance < 0.65);
  // Stall time: every update from the first braking one on (v^c = [1, 0] != 0),
  // plus any earlier update with |v*| < 0.05 |v^c|.
  double stall = 0.0;
  long braking_updates = 0;
  for (size_t f = 0; f + 1 < tr.frames(); f += stride) {
    if (Norm(tr.vs(f, 0)) < 0.05 * Norm(tr.vc(f, 0))) stall += stride * dt;
    if (tr.status(f, 0) == static_cast<int>(FilterStatus::kBraking)) ++braking_updates;
  }
  CHECK(s.stall_time[0] == Approx(stall).margin(1e-12));
  CHECK(s.stall_time[0] >= 8.0 - s.braking_time[0] - 1e-9);
  CHECK(s.status_counts[static_cast<int>(FilterStatus::kBraking)] == braking_updates);
  CHECK(braking_updates == static_cast<long>((tr.frames() - 1 - first) / stride));
}

TEST_CASE("time_to_goal is the first instant within the goal tolerance",
          "[sim][simulator][metrics]") {
  SimWorld w;
  CommandSpec go;
  go.type = CommandSpec::Type::kGotoGoal;
  go.goal = V2(2.0, 1.0);
  go.gain = 2.0;
  go.vmax = 0.5;
  go.tolerance = 0.01;
  w.agents.push_back(Agent("seeker", Ideal(), V2(-1.0, -3.0), go));
  w.agents.push_back(Agent("drifter", Ideal(), V2(10.0, 10.0), Constant(0.1, 0.0)));
  auto filter = Make(Params(FilterType::kRprf, 0.6, 0.65, 0.75));
  const double dt = 1e-3;
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, Config(dt, dt, 15.0), &sink);
  const Trace tr{sink};
  double reached = std::numeric_limits<double>::quiet_NaN();
  for (size_t f = 0; f < tr.frames(); ++f) {
    if (Dist(tr.p(f, 0), go.goal.data()) <= go.tolerance) {
      reached = sink.t[f];
      break;
    }
  }
  REQUIRE(!std::isnan(reached));
  CHECK(s.time_to_goal[0] == reached);
  CHECK(std::isnan(s.time_to_goal[1]));
  // Continuous time: speed vmax until |p - goal| = vmax / k, then exponential at rate k.
  const double d0 = std::hypot(3.0, 4.0), r1 = go.vmax / go.gain;
  const double t_exact = (d0 - r1) / go.vmax + std::log(r1 / go.tolerance) / go.gain;
  CHECK(reached == Approx(t_exact).epsilon(0.01));
}

// ---------------------------------------------------------------------------
// Outcomes.

TEST_CASE("A diverging actuation model stops the run with status non_finite", "[sim][simulator]") {
  // Built with MakeLinearModel directly: ValidateLinear would refuse it.
  Eigen::MatrixXd A = 500.0 * Eigen::MatrixXd::Identity(2, 2), I = Eigen::MatrixXd::Identity(2, 2);
  REQUIRE(!safeqp::ValidateLinear(A, I, I, 2).empty());
  SimWorld w;
  w.agents.push_back(Agent("steady", Ideal(), V2(-3.0, 0.0), Constant(0.1, 0.0)));
  SimAgent bad =
      Agent("unstable", safeqp::MakeLinearModel(A, I, I), V2(3.0, 0.0), Constant(0.0, 0.1));
  bad.z0 = V2(1e-3, 0.0);
  w.agents.push_back(bad);
  AddObstacle(&w, "o", 0.0, 5.0);
  auto filter = Make(Params(FilterType::kRp, 0.6, 0.65, 0.75));
  const double dt = 1e-3;
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, Config(dt, dt, 5.0), &sink);
  CHECK(s.status == safeqp::RunStatus::kNonFinite);
  CHECK(s.message.find("unstable") != std::string::npos);
  CHECK(s.message.find("t = ") != std::string::npos);
  // The frames up to then are kept, every one of them finite.
  REQUIRE(!sink.t.empty());
  CHECK(sink.t.back() < 5.0);
  CHECK(sink.t.back() == s.end_time);
  CHECK(sink.t.size() == static_cast<size_t>(s.steps));
  CHECK(std::all_of(sink.p.begin(), sink.p.end(), [](double x) { return std::isfinite(x); }));
  // z grows as 1e-3 exp(500 t): it overflows near t = ln(1e3 DBL_MAX) / 500 = 1.43 s.
  CHECK(s.end_time > 1.3);
  CHECK(s.end_time < 1.5);
  const std::string t_next = std::to_string(s.end_time + dt);
  CHECK(s.message.find(t_next.substr(0, 5)) != std::string::npos);
}

TEST_CASE("A cancel flag set before the run interrupts it at once", "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("a", Ideal(), V2(0.0, 0.0), Constant(1.0, 0.0)));
  auto filter = Make(Params(FilterType::kRp, 0.6, 0.65, 0.75));
  std::atomic<bool> cancel{true};
  MemorySink sink;
  const RunSummary s = safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 1.0), &sink, &cancel);
  CHECK(s.status == safeqp::RunStatus::kInterrupted);
  CHECK(s.message.find("interrupted") != std::string::npos);
  CHECK(s.end_time < 1.0);
  CHECK(sink.t.size() <= 2);
  CHECK(sink.summary_.status == safeqp::RunStatus::kInterrupted);  // End is still called
}

namespace {
// Sets a flag after `after` frames, or fails at that frame.
class TriggerSink final : public safeqp::TraceSink {
 public:
  TriggerSink(std::atomic<bool>* flag, size_t after, bool fail)
      : flag_(flag), after_(after), fail_(fail) {}
  void Begin(const safeqp::TraceInfo& info) override { expected = info.expected_frames; }
  bool Record(const safeqp::TraceFrame&) override {
    if (++frames == after_) {
      if (fail_) return false;
      flag_->store(true);
    }
    return true;
  }
  void End(const RunSummary& s) override { summary = s; }
  size_t frames = 0;
  long expected = 0;
  RunSummary summary;

 private:
  std::atomic<bool>* flag_;
  size_t after_;
  bool fail_;
};
}  // namespace

TEST_CASE("Cancelling mid-run and a failing sink end the run with their statuses",
          "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("a", Ideal(), V2(0.0, 0.0), Constant(1.0, 0.0)));
  auto filter = Make(Params(FilterType::kRp, 0.6, 0.65, 0.75));
  std::atomic<bool> cancel{false};
  TriggerSink stop(&cancel, 101, false);
  const RunSummary s = safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 1.0), &stop, &cancel);
  CHECK(s.status == safeqp::RunStatus::kInterrupted);
  CHECK(stop.frames == 101);
  CHECK(s.end_time == Approx(0.1).epsilon(1e-12));
  CHECK(stop.expected == 1001);
  CHECK(stop.summary.status == safeqp::RunStatus::kInterrupted);

  std::atomic<bool> never{false};
  TriggerSink fail(&never, 50, true);
  const RunSummary s2 = safeqp::Simulate(w, *filter, Config(1e-3, 1e-3, 1.0), &fail, &never);
  CHECK(s2.status == safeqp::RunStatus::kSinkError);
  CHECK(fail.frames == 50);
}

TEST_CASE("record_every decimates frames and always keeps the last", "[sim][simulator]") {
  SimWorld w;
  w.agents.push_back(Agent("a", FirstOrder(0.2), V2(0.0, 0.0), Constant(1.0, 0.0)));
  auto filter = Make(Params(FilterType::kRp, 0.6, 0.65, 0.75));
  SimulationConfig cfg = Config(1e-3, 1e-3, 1.0);
  cfg.record_every = 7;
  MemorySink sink, full;
  safeqp::Simulate(w, *filter, cfg, &sink);
  cfg.record_every = 1;
  safeqp::Simulate(w, *filter, cfg, &full);
  CHECK(static_cast<long>(sink.t.size()) == sink.info.expected_frames);
  CHECK(sink.t.size() == 1000 / 7 + 2);
  CHECK(sink.t.back() == full.t.back());
  for (size_t f = 0; f + 1 < sink.t.size(); ++f) {
    CHECK(sink.t[f] == full.t[7 * f]);
    CHECK(sink.p[2 * f] == full.p[14 * f]);
    CHECK(sink.z[2 * f] == full.z[14 * f]);
  }
  CHECK(sink.info.total_state == 2);
  CHECK(sink.info.state_dims == std::vector<int>{2});
}

// ---------------------------------------------------------------------------
// Reproducibility.

TEST_CASE("Same world and seed give bit-identical traces", "[sim][simulator]") {
  SimWorld w;
  w.D = 0.2;
  w.agents.push_back(Agent("a", Crazyflie(), V2(-1.0, 0.02), Constant(1.0, 0.0)));
  w.agents.push_back(Agent("b", FirstOrder(0.3), V2(1.0, 0.0), Constant(-1.0, 0.1)));
  AddObstacle(&w, "o1", 0.1, 0.8);
  FilterParams fp = Params(FilterType::kRprf, 0.2, 0.3, 0.3);
  fp.c_P = 1.0;
  auto filter = Make(fp);
  const SimulationConfig cfg = Config(1e-3, 2e-3, 3.0);
  MemorySink a, b;
  safeqp::Simulate(w, *filter, cfg, &a);
  safeqp::Simulate(w, *filter, cfg, &b);
  CHECK(AllEqual(a, b));
  CHECK(a.t.size() == 3001);
}

namespace {

// The discretised (Pzz, Pzu) of a model, identified by stepping unit vectors.
Eigen::MatrixXd DiscreteMatrix(const ActuationModel& m, double dt) {
  const int n = m.dim(), nz = m.state_dim();
  auto st = m.Discretize(dt);
  Eigen::MatrixXd out(nz, nz + n);
  for (int j = 0; j < nz + n; ++j) {
    VectorXd p = VectorXd::Zero(n), z = VectorXd::Zero(nz), u = VectorXd::Zero(n);
    if (j < nz)
      z[j] = 1.0;
    else
      u[j - nz] = 1.0;
    st->Step(p.data(), z.data(), u.data());
    out.col(j) = z;
  }
  return out;
}

safeqp::Scenario Sec6c() {
  const safeqp::LoadResult r =
      safeqp::LoadScenarioFile(std::string(SAFEQP_SOURCE_DIR) + "/scenarios/paper/sec6c.yaml");
  REQUIRE(r.ok());
  return r.scenario;
}

}  // namespace

TEST_CASE("Scenario::BuildWorld draws per-agent models from the seed", "[sim][simulator]") {
  safeqp::Scenario sc = Sec6c();
  for (auto& a : sc.agents) a.actuation.time_scale_sigma = 0.2;
  REQUIRE(!safeqp::HasErrors(sc.Validate()));
  const SimWorld w1 = sc.BuildWorld(), w2 = sc.BuildWorld();
  REQUIRE(w1.agents.size() == 3);
  std::vector<Eigen::MatrixXd> m1, m2;
  for (int i = 0; i < 3; ++i) {
    m1.push_back(DiscreteMatrix(*w1.agents[i].model, 0.01));
    m2.push_back(DiscreteMatrix(*w2.agents[i].model, 0.01));
    CHECK(m1[i] == m2[i]);
    // Agent i's model is its spec built with MixSeed(seed + i).
    const auto expected = sc.agents[i].actuation.Build(2, safeqp::MixSeed(sc.simulation.seed + i));
    CHECK(m1[i] == DiscreteMatrix(*expected, 0.01));
  }
  CHECK((m1[0] - m1[1]).norm() > 1e-6);
  CHECK((m1[1] - m1[2]).norm() > 1e-6);
  sc.simulation.seed = 2;
  const SimWorld w3 = sc.BuildWorld();
  CHECK((DiscreteMatrix(*w3.agents[0].model, 0.01) - m1[0]).norm() > 1e-6);

  // Without uncertainty every agent has the nominal model.
  for (auto& a : sc.agents) a.actuation.time_scale_sigma = 0.0;
  const SimWorld w0 = sc.BuildWorld();
  CHECK(DiscreteMatrix(*w0.agents[0].model, 0.01) == DiscreteMatrix(*w0.agents[2].model, 0.01));
  CHECK(DiscreteMatrix(*w0.agents[0].model, 0.01) == DiscreteMatrix(*Crazyflie(), 0.01));

  // Same world, same seed: identical runs; another seed: another run.
  for (auto& a : sc.agents) a.actuation.time_scale_sigma = 0.2;
  sc.simulation.duration = 2.0;
  sc.simulation.seed = 1;
  auto filter = Make(sc.filters[0]);
  MemorySink a, b, c;
  safeqp::Simulate(sc.BuildWorld(), *filter, sc.simulation, &a);
  safeqp::Simulate(sc.BuildWorld(), *filter, sc.simulation, &b);
  sc.simulation.seed = 7;
  safeqp::Simulate(sc.BuildWorld(), *filter, sc.simulation, &c);
  CHECK(AllEqual(a, b));
  CHECK(a.p != c.p);
}

TEST_CASE("Scenario::BuildWorld starts agents in the steady state of initial_velocity",
          "[sim][simulator]") {
  safeqp::Scenario sc = Sec6c();
  sc.agents[1].initial_velocity = V2(0.4, -0.3);
  REQUIRE(!safeqp::HasErrors(sc.Validate()));
  const SimWorld w = sc.BuildWorld();
  double v[2];
  const double zero[2] = {0.0, 0.0};
  w.agents[1].model->Output(w.agents[1].z0.data(), zero, v);
  CHECK(v[0] == Approx(0.4).margin(1e-13));
  CHECK(v[1] == Approx(-0.3).margin(1e-13));
  CHECK(w.agents[0].z0.norm() == 0.0);
  CHECK(w.agents[1].p0 == sc.agents[1].position);
  CHECK(w.D == 0.2);
}

// ---------------------------------------------------------------------------
// The paper's claims (SPEC section 5).

TEST_CASE("Sec. VI-B: RP collides between the obstacles, RPRF passes the gap",
          "[sim][simulator][paper]") {
  // Crazyflie model, v^c = [2, -2], p(0) = [-2, 2], z(0) = 0, obstacles +-[0.5, 0.5].
  SimWorld w;
  w.D = 0.6;
  w.agents.push_back(Agent("q1", Crazyflie(), V2(-2.0, 2.0), Constant(2.0, -2.0)));
  AddObstacle(&w, "o1", 0.5, 0.5);
  AddObstacle(&w, "o2", -0.5, -0.5);
  FilterParams rp = Params(FilterType::kRp, 0.6, 0.65, 0.75);
  rp.delta = 100.0;
  FilterParams rprf = Params(FilterType::kRprf, 0.6, 0.65, 0.75);
  rprf.delta = 100.0;
  rprf.n_p = 11;
  rprf.c_K = 1.0;
  rprf.c_P = 2.0 * std::sqrt(2.0);
  const SimulationConfig cfg = Config(1e-3, 1e-3, 12.0);
  MemorySink srp, srprf;
  const RunSummary a = safeqp::Simulate(w, *Make(rp), cfg, &srp);
  const RunSummary b = safeqp::Simulate(w, *Make(rprf), cfg, &srprf);
  REQUIRE(a.status == safeqp::RunStatus::kCompleted);
  REQUIRE(b.status == safeqp::RunStatus::kCompleted);
  CAPTURE(a.min_distance, b.min_distance, a.max_vstar_rate, b.max_vstar_rate);
  CHECK(a.min_distance < 0.6);
  CHECK(a.collision);
  CHECK(b.min_distance >= 0.6);
  CHECK(!b.collision);
  CHECK(FinalPosition(srprf, 0)[0] > 1.0);  // through the gap
  CHECK(std::isnan(b.braking_time[0]));
  // RP's v* jumps: its rate dwarfs RPRF's.
  CHECK(a.max_vstar_rate > 2.0 * b.max_vstar_rate);
}

TEST_CASE("Sec. VI-C: both filters avoid collision, RP's v*_1 changes suddenly",
          "[sim][simulator][paper]") {
  const safeqp::Scenario sc = Sec6c();
  REQUIRE(sc.filters.size() == 2);
  REQUIRE(sc.filters[0].type == FilterType::kRp);
  REQUIRE(sc.filters[1].type == FilterType::kRprf);
  const SimWorld w = sc.BuildWorld();
  REQUIRE(w.D == 0.2);
  const RunSummary rp = safeqp::Simulate(w, *Make(sc.filters[0]), sc.simulation, nullptr);
  const RunSummary rprf = safeqp::Simulate(w, *Make(sc.filters[1]), sc.simulation, nullptr);
  REQUIRE(rp.status == safeqp::RunStatus::kCompleted);
  REQUIRE(rprf.status == safeqp::RunStatus::kCompleted);
  CAPTURE(rp.min_distance, rprf.min_distance, rp.agent_max_vstar_rate[0],
          rprf.agent_max_vstar_rate[0]);
  CHECK(!rp.collision);
  CHECK(!rprf.collision);
  CHECK(rp.min_distance >= 0.2);
  CHECK(rprf.min_distance >= 0.2);
  CHECK(rp.agent_max_vstar_rate[0] > 2.0 * rprf.agent_max_vstar_rate[0]);
}

TEST_CASE("Sec. VI-B outcome does not hinge on dt or on where upstream the agent starts",
          "[sim][simulator][paper][slow]") {
  // The paper gives no initial state: the claim should hold for any start on the
  // approach line (and slightly off it), at dt = 1e-3 and 5e-4.
  FilterParams rp = Params(FilterType::kRp, 0.6, 0.65, 0.75);
  FilterParams rprf = Params(FilterType::kRprf, 0.6, 0.65, 0.75);
  rprf.n_p = 11;
  rprf.c_K = 1.0;
  rprf.c_P = 2.0 * std::sqrt(2.0);
  auto f_rp = Make(rp), f_rprf = Make(rprf);
  for (double s0 : {1.5, 2.0, 3.0}) {
    for (double off : {0.0, 0.02}) {
      for (double dt : {1e-3, 5e-4}) {
        CAPTURE(s0, off, dt);
        SimWorld w;
        w.D = 0.6;
        w.agents.push_back(Agent("q1", Crazyflie(), V2(-s0 + off, s0 + off), Constant(2.0, -2.0)));
        AddObstacle(&w, "o1", 0.5, 0.5);
        AddObstacle(&w, "o2", -0.5, -0.5);
        MemorySink sink;
        const RunSummary a = safeqp::Simulate(w, *f_rp, Config(dt, dt, 12.0), nullptr);
        const RunSummary b = safeqp::Simulate(w, *f_rprf, Config(dt, dt, 12.0), &sink);
        CHECK(a.collision);
        CHECK(!b.collision);
        CHECK(FinalPosition(sink, 0)[0] > 1.0);
      }
    }
  }
}

TEST_CASE("Sec. VI-C claims hold at finer steps and under actuation time-scale uncertainty",
          "[sim][simulator][paper][slow]") {
  safeqp::Scenario sc = Sec6c();
  auto f_rp = Make(sc.filters[0]), f_rprf = Make(sc.filters[1]);
  for (double dt : {5e-4, 2.5e-4}) {
    CAPTURE(dt);
    sc.simulation.dt = sc.simulation.dt_control = dt;
    const SimWorld w = sc.BuildWorld();
    const RunSummary a = safeqp::Simulate(w, *f_rp, sc.simulation, nullptr);
    const RunSummary b = safeqp::Simulate(w, *f_rprf, sc.simulation, nullptr);
    CHECK(!a.collision);
    CHECK(!b.collision);
    CHECK(a.agent_max_vstar_rate[0] > 2.0 * b.agent_max_vstar_rate[0]);
  }
  // Each quadrotor 1/s times as fast as identified, log(s) ~ N(0, 0.2^2).
  sc.simulation.dt = sc.simulation.dt_control = 1e-3;
  for (auto& a : sc.agents) a.actuation.time_scale_sigma = 0.2;
  REQUIRE(!safeqp::HasErrors(sc.Validate()));
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    CAPTURE(seed);
    sc.simulation.seed = seed;
    const SimWorld w = sc.BuildWorld();
    const RunSummary a = safeqp::Simulate(w, *f_rp, sc.simulation, nullptr);
    const RunSummary b = safeqp::Simulate(w, *f_rprf, sc.simulation, nullptr);
    CHECK(!a.collision);
    CHECK(!b.collision);
    CHECK(a.agent_max_vstar_rate[0] > 2.0 * b.agent_max_vstar_rate[0]);
  }
}
