// Liveness: the deadlock verdict of core/run_metrics.h on its own (against a
// post-hoc scan of the stuck stretches) and on whole runs.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/core/actuation.h"
#include "safeqp/core/run_metrics.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Eigen::VectorXd;
using safeqp::CommandSpec;
using safeqp::RunSummary;
using safeqp::SimAgent;
using safeqp::SimWorld;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// right_hand turning by `angle` after `after` s stuck, for `hold` s.
safeqp::DeadlockBreaking RightHand(double angle, double after, double hold) {
  safeqp::DeadlockBreaking b;
  b.rule = safeqp::DeadlockBreaking::Rule::kRightHand;
  b.angle = angle;
  b.after = after;
  b.hold = hold;
  return b;
}

// keep_right biasing by up to `angle` from the neighbours within `range` m.
safeqp::DeadlockBreaking KeepRight(double angle, double range) {
  safeqp::DeadlockBreaking b;
  b.rule = safeqp::DeadlockBreaking::Rule::kKeepRight;
  b.angle = angle;
  b.range = range;
  return b;
}

SimAgent Agent(const char* name, double x, double y) {
  SimAgent a;
  a.name = name;
  a.model = safeqp::MakeIdealModel(2);
  a.p0 = VectorXd(2);
  a.p0 << x, y;
  a.z0 = VectorXd::Zero(0);
  return a;
}

// Expected per-agent figures from the stuck flags of every update: maximal
// stretches of consecutive stuck updates at least `need` long.
struct Expected {
  double start = kNaN, time = 0.0;
  bool at_end = false;
};
Expected Scan(const std::vector<bool>& stuck, double dtc, long need) {
  Expected e;
  const long K = static_cast<long>(stuck.size());
  for (long k = 0; k < K;) {
    if (!stuck[k]) {
      ++k;
      continue;
    }
    long end = k;
    while (end < K && stuck[end]) ++end;
    if (end - k >= need) {
      if (std::isnan(e.start)) e.start = k * dtc;
      e.time += (end - k) * dtc;
      if (end == K) e.at_end = true;
    }
    k = end;
  }
  return e;
}

}  // namespace

TEST_CASE("RunMetrics: deadlock is a stuck stretch of kDeadlockTime, not at goal, not braking",
          "[liveness][metrics]") {
  SimWorld w;
  w.dim = 2;
  w.D = 0.2;
  w.agents = {Agent("g0", 0, 0), Agent("g1", 5, 0), Agent("c2", 0, 5)};
  for (int i = 0; i < 2; ++i) {
    CommandSpec& c = w.agents[i].command;
    c.type = CommandSpec::Type::kGotoGoal;
    c.goal = VectorXd::Zero(2);
    c.goal << 10.0 * (i + 1), 0.0;
    c.tolerance = 0.1;
  }
  w.agents[2].command.type = CommandSpec::Type::kConstant;
  w.agents[2].command.velocity = VectorXd::Ones(2);
  const double dtc = 0.02;
  const long need = static_cast<long>(std::ceil(safeqp::kDeadlockTime / dtc - 1e-9));
  const int K = 600;
  RunSummary sum;
  safeqp::RunMetrics m(w, dtc, &sum);
  std::mt19937 rng(17);
  std::geometric_distribution<int> run_length(1.0 / 40.0);
  std::vector<std::vector<bool>> expect_stuck(3);
  std::vector<int> left(3, 0);
  std::vector<bool> state(3, false);
  std::vector<double> p = {0, 0, 5, 0, 0, 5}, v(6, 0.0), vs(6), vc(6), nd2(3, 0.0);
  std::vector<int> nearest(3, -1), it(3, 1);
  std::vector<std::int8_t> st(3, 0);
  const int brake_at = 450;
  for (int k = 0; k < K; ++k) {
    const double t = k * dtc;
    for (int i = 0; i < 3; ++i) {
      if (left[i] == 0) {
        state[i] = !state[i];
        left[i] = 1 + run_length(rng);
      }
      --left[i];
      // Agent 1 sits on its goal for updates 200..299 (stuck or not, no deadlock there).
      const bool on_goal = i == 1 && k >= 200 && k < 300;
      p[2 * i] = on_goal ? 20.0 + 0.05 : 5.0 + 0.001 * k;
      const bool braking = i == 2 && k >= brake_at;
      st[i] = braking ? 2 : 0;
      vc[2 * i] = 1.0;
      vc[2 * i + 1] = -0.5;
      // Stuck: |v*| = 0.04 |v^c| (below 0.05); moving: 0.06 |v^c| (above).
      const double f = braking ? 0.0 : (state[i] ? 0.04 : 0.06);
      vs[2 * i] = f * vc[2 * i];
      vs[2 * i + 1] = f * vc[2 * i + 1];
      expect_stuck[i].push_back(state[i] && !on_goal && !braking);
    }
    m.OnControl(t, vs.data(), vc.data(), st.data(), it.data());
    m.OnStep(t, p.data(), v.data(), vs.data(), nd2.data(), nearest.data());
    // A step between control updates changes nothing of the verdict.
    m.OnStep(t + 0.5 * dtc, p.data(), v.data(), vs.data(), nd2.data(), nearest.data());
  }
  m.Finish(p.data());
  long deadlocked = 0, at_end = 0;
  for (int i = 0; i < 3; ++i) {
    const Expected e = Scan(expect_stuck[i], dtc, need);
    INFO("agent " << i);
    if (std::isnan(e.start)) {
      CHECK(std::isnan(sum.deadlock_start[i]));
    } else {
      CHECK(sum.deadlock_start[i] == Approx(e.start).margin(1e-12));
      ++deadlocked;
    }
    CHECK(sum.deadlock_time[i] == Approx(e.time).margin(1e-9));
    at_end += e.at_end;
  }
  REQUIRE(deadlocked >= 2);  // the random stretches include deadlocks (seeded)
  CHECK(sum.deadlocked_agents == deadlocked);
  CHECK(sum.deadlocked_at_end == at_end);
  CHECK(sum.braked_agents == 1);
  CHECK(sum.braking_time[2] == Approx(brake_at * dtc));
  CHECK(sum.goal_agents == 2);
  CHECK(sum.reached_goal == 1);
  CHECK(sum.time_to_goal[1] == Approx(200 * dtc));
}

TEST_CASE("RunMetrics: a stretch one update short of kDeadlockTime is no deadlock",
          "[liveness][metrics]") {
  SimWorld w;
  w.agents = {Agent("a", 0, 0)};
  w.agents[0].command.type = CommandSpec::Type::kConstant;
  w.agents[0].command.velocity = VectorXd::Ones(2);
  const double dtc = 0.05;
  const long need = static_cast<long>(std::ceil(safeqp::kDeadlockTime / dtc - 1e-9));
  for (long len : {need - 1, need}) {
    RunSummary sum;
    safeqp::RunMetrics m(w, dtc, &sum);
    std::vector<double> p = {0, 0}, v = {0, 0}, vc = {1, 1}, nd2 = {0};
    std::vector<int> nearest = {-1}, it = {1};
    std::vector<std::int8_t> st = {0};
    for (long k = 0; k < len + 3; ++k) {
      const bool stuck = k >= 2 && k < 2 + len;
      std::vector<double> vs = {stuck ? 0.0 : 1.0, stuck ? 0.0 : 1.0};
      m.OnControl(k * dtc, vs.data(), vc.data(), st.data(), it.data());
      m.OnStep(k * dtc, p.data(), v.data(), vs.data(), nd2.data(), nearest.data());
    }
    m.Finish(p.data());
    INFO("stretch of " << len << " updates, " << need << " needed");
    CHECK(sum.deadlocked_agents == (len >= need ? 1 : 0));
    CHECK(sum.deadlocked_at_end == 0);
    if (len >= need) {
      CHECK(sum.deadlock_start[0] == Approx(2 * dtc));
      CHECK(sum.deadlock_time[0] == Approx(len * dtc));
    }
  }
}

// ---------------------------------------------------------------------------
// Braking release (safety_filter.h) on the 8-agent circle swap, where RPRF
// brakes in the jam at the centre.

namespace {

using safeqp::FilterParams;
using safeqp::FilterStatus;
using safeqp::LoadResult;
using safeqp::MemorySink;
using safeqp::Scenario;

Scenario LoadCircle8(const std::vector<std::string>& sets) {
  const LoadResult r = safeqp::LoadScenarioFile(
      std::string(SAFEQP_SOURCE_DIR) + "/scenarios/more/circle8.yaml", sets);
  std::string msgs;
  for (const auto& e : r.errors) msgs += e.ToString() + "\n";
  INFO(msgs);
  REQUIRE(r.ok());
  return r.scenario;
}

struct Traced {
  RunSummary sum;
  MemorySink sink;
};

void RunRprf(const Scenario& s, Traced* out) {
  const FilterParams& fp = s.filters[1];
  REQUIRE(fp.type == safeqp::FilterType::kRprf);
  const auto filter = safeqp::SafetyFilter::Create(fp, s.dimension);
  REQUIRE(filter);
  const SimWorld w = s.BuildWorld();
  out->sum = safeqp::Simulate(w, *filter, s.simulation, &out->sink);
}

// a^r_k of agent i at snapshot positions p (agents) and obstacles, straight
// from [eq.chi.A_ia_i, eq.reshapedfeasibleset.api].
std::vector<double> ReshapedOffsets(const Scenario& s, int filter, const std::vector<double>& p,
                                    int i) {
  const FilterParams& fp = s.filters[filter];
  const safeqp::PositiveBasis basis = fp.MakeBasis(2);
  const int n_p = static_cast<int>(basis.rows.rows());
  std::vector<std::array<double, 2>> others;
  for (size_t j = 0; j < s.agents.size(); ++j) {
    if (static_cast<int>(j) != i) others.push_back({p[2 * j], p[2 * j + 1]});
  }
  for (const auto& o : s.obstacles) others.push_back({o.position[0], o.position[1]});
  std::vector<double> a_r(n_p, -std::numeric_limits<double>::infinity());
  for (const auto& q : others) {
    const double dx = p[2 * i] - q[0], dy = p[2 * i + 1] - q[1];
    const double dist = std::hypot(dx, dy);
    const double a_s = fp.barrier.Offset(dist) / fp.delta;
    for (int k = 0; k < n_p; ++k) {
      const double K = -(basis.rows(k, 0) * dx + basis.rows(k, 1) * dy) / dist;
      const double sat = std::min(std::max(fp.c_K * (basis.c_A - K), 0.0), 1.0);
      a_r[k] = std::max(a_r[k], K * a_s - sat * (K * a_s + fp.c_P / fp.delta));
    }
  }
  return a_r;
}

double Norm2(const double* x) { return std::hypot(x[0], x[1]); }

}  // namespace

TEST_CASE("Braking release: absent, or latch with any ramp, is the paper's rule bit for bit",
          "[liveness][braking]") {
  const std::vector<std::string> base = {"simulation.duration=20"};
  Traced absent, latch;
  RunRprf(LoadCircle8(base), &absent);
  std::vector<std::string> sets = base;
  sets.push_back("filters[1].braking={release: latch, ramp: 0.3, margin: 2}");
  RunRprf(LoadCircle8(sets), &latch);
  REQUIRE(absent.sum.braked_agents > 0);  // the case exercises braking
  CHECK(absent.sink.v_star == latch.sink.v_star);
  CHECK(absent.sink.p == latch.sink.p);
  CHECK(absent.sink.d == latch.sink.d);
  CHECK(absent.sink.status == latch.sink.status);
  // Latched: once braking, an agent brakes at every later update.
  const int na = absent.sink.info.num_agents;
  const size_t frames = absent.sink.t.size();
  for (int i = 0; i < na; ++i) {
    bool braked = false;
    for (size_t f = 0; f + 1 < frames; ++f) {
      const bool b =
          absent.sink.status[f * na + i] == static_cast<std::int8_t>(FilterStatus::kBraking);
      if (braked) REQUIRE(b);
      braked = braked || b;
    }
  }
}

TEST_CASE("Braking release: never into an empty reshaped set, the ramp keeps its Lipschitz bound",
          "[liveness][braking]") {
  // circle32_liveness: filters[2] is RPRF with release: when_feasible, ramp 0.5 s;
  // dt_control = 10 dt, so recording every 10th step records every control update.
  const LoadResult lr = safeqp::LoadScenarioFile(
      std::string(SAFEQP_SOURCE_DIR) + "/scenarios/more/circle32_liveness.yaml",
      {"simulation.duration=30", "simulation.deadlock_breaking={rule: none}",
       "simulation.record_every=10"});
  REQUIRE(lr.ok());
  const Scenario& s = lr.scenario;
  const int fi = 2;
  const double ramp = s.filters[fi].braking.ramp;
  REQUIRE(s.filters[fi].braking.release == safeqp::BrakingRelease::kWhenFeasible);
  Traced run;
  {
    const auto filter = safeqp::SafetyFilter::Create(s.filters[fi], s.dimension);
    run.sum = safeqp::Simulate(s.BuildWorld(), *filter, s.simulation, &run.sink);
  }
  const MemorySink& tr = run.sink;
  const int na = tr.info.num_agents;
  const double dtc = tr.info.dt_control;
  REQUIRE(tr.info.record_every * tr.info.dt == Approx(dtc));  // every frame a control update
  const size_t frames = tr.t.size() - 1;  // the last frame is t = N dt, no update
  // v_QP: a fresh filter (paper's rule, no history) on each recorded snapshot.
  FilterParams plain = s.filters[fi];
  plain.braking = safeqp::BrakingPolicy();
  const auto fresh = safeqp::SafetyFilter::Create(plain, 2);
  const int m = na - 1 + static_cast<int>(s.obstacles.size());
  safeqp::FilterWorkspace ws(m, plain.n_p);
  long releases = 0, ramped = 0, ok_updates = 0;
  std::vector<double> prev_u(2 * na, 0.0);
  std::vector<int> prev_ok(na, 0);
  for (size_t f = 0; f < frames; ++f) {
    const std::vector<double> p(tr.p.begin() + f * 2 * na, tr.p.begin() + (f + 1) * 2 * na);
    for (int i = 0; i < na; ++i) {
      const double* vs = &tr.v_star[(f * na + i) * 2];
      const double d = tr.d[f * na + i];
      const bool ok = tr.status[f * na + i] == static_cast<std::int8_t>(FilterStatus::kOk);
      std::vector<double> nb;
      for (int j = 0; j < na; ++j) {
        if (j != i) nb.insert(nb.end(), {p[2 * j], p[2 * j + 1]});
      }
      for (const auto& o : s.obstacles) nb.insert(nb.end(), {o.position[0], o.position[1]});
      safeqp::FilterState st;
      safeqp::FilterResult u;
      fresh->Evaluate(&p[2 * i], nb.data(), m, &tr.v_c[(f * na + i) * 2], &st, &ws, &u);
      INFO("t = " << tr.t[f] << ", agent " << i);
      if (ok) {
        ++ok_updates;
        // (v*, d) witnesses a non-empty reshaped set: d > 0 and A^r v*/d <= -a^r.
        REQUIRE(d > 0.0);
        const std::vector<double> a_r = ReshapedOffsets(s, fi, p, i);
        const safeqp::PositiveBasis basis = plain.MakeBasis(2);
        double worst = -1e300, scale = 0.0;
        for (size_t k = 0; k < a_r.size(); ++k) {
          worst =
              std::max(worst, basis.rows(k, 0) * vs[0] / d + basis.rows(k, 1) * vs[1] / d + a_r[k]);
          scale = std::max(scale, std::fabs(a_r[k]));
        }
        CHECK(worst <= 1e-9 * scale);
        REQUIRE(u.status == FilterStatus::kOk);  // the paper's filter would not brake here
        const double uk = Norm2(u.v_star.data());
        const double step = std::hypot(vs[0] - tr.v_star[((f - (f > 0)) * na + i) * 2],
                                       vs[1] - tr.v_star[((f - (f > 0)) * na + i) * 2 + 1]);
        if (f > 0 && !prev_ok[i]) {
          ++releases;  // from braking (or singular) to ok: a step from 0
          CHECK(Norm2(vs) <= dtc / ramp * uk + 1e-12);
        } else if (f > 0) {
          const double du =
              std::hypot(u.v_star[0] - prev_u[2 * i], u.v_star[1] - prev_u[2 * i + 1]);
          const double bound = du + dtc / ramp * Norm2(&prev_u[2 * i]);
          CHECK(step <= bound + 1e-9);
          if (Norm2(vs) < uk - 1e-12) ++ramped;
        }
      }
      prev_ok[i] = ok;
      prev_u[2 * i] = u.status == FilterStatus::kOk ? u.v_star[0] : 0.0;
      prev_u[2 * i + 1] = u.status == FilterStatus::kOk ? u.v_star[1] : 0.0;
    }
  }
  INFO(releases << " releases, " << ramped << " ramped updates of " << ok_updates);
  REQUIRE(releases > 0);  // the case exercises the release
  CHECK(ramped > 0);
  CHECK(!run.sum.collision);
}

// ---------------------------------------------------------------------------
// Deadlock-breaking commands (command.h).

TEST_CASE("Deadlock breaking: right_hand rotates v^c clockwise for `hold` after `after` stuck",
          "[liveness][command]") {
  const safeqp::DeadlockBreaking b = RightHand(0.6, 0.1, 0.2);
  const double dtc = 0.01;
  safeqp::BreakingState st;
  const double stuck_v[2] = {0.0, 0.0}, moving_v[2] = {1.0, 0.0};
  int rotated = 0, first = -1;
  for (int k = 0; k < 100; ++k) {
    double v[2] = {2.0, 0.0};
    // Stuck from update 5 on; moving again at 40..59.
    const bool moving = k < 5 || (k >= 40 && k < 60);
    safeqp::ApplyDeadlockBreaking(b, 2, dtc, 7, 3, moving ? moving_v : stuck_v, &st, v);
    CHECK(std::hypot(v[0], v[1]) == Approx(2.0));
    const bool rot = std::fabs(v[1]) > 1e-12;
    if (rot) {
      if (first < 0) first = k;
      if (k - first < 20) {  // the first episode: theta sin(pi j / 21), j = 1..20
        const double phi = -0.6 * std::sin(M_PI * (k - first + 1) / 21.0);
        CHECK(v[0] == Approx(2.0 * std::cos(phi)));
        CHECK(v[1] == Approx(2.0 * std::sin(phi)));  // clockwise: to the right of +x
        CHECK(v[1] < 0.0);
      }
      ++rotated;
    }
  }
  // 10 stuck updates (5..14) trigger at update 14, an episode lasts 20 updates
  // (14..33); 34..39 stuck, 40..59 moving; then 60..69 trigger at 69 (69..88) and
  // 89..98 at 98 (98, 99 before the end).
  CHECK(first == 14);
  CHECK(st.episodes == 3);
  CHECK(rotated == 20 + 20 + 2);
}

TEST_CASE("Deadlock breaking: perturb is reproducible from the seed and thread count free",
          "[liveness][command]") {
  std::vector<std::string> sets = {
      "simulation.duration=8",
      "simulation.deadlock_breaking={rule: perturb, angle: 1.2, after: 0.3, hold: 0.5}"};
  Scenario s = LoadCircle8(sets);
  const SimWorld w = s.BuildWorld();
  const auto filter = safeqp::SafetyFilter::Create(s.filters[1], 2);
  MemorySink a, b, c;
  const RunSummary ra = safeqp::Simulate(w, *filter, s.simulation, &a);
  safeqp::ExecutionOptions two;
  two.threads = 2;
  safeqp::Simulate(w, *filter, s.simulation, &b, nullptr, two);
  CHECK(a.v_c == b.v_c);
  CHECK(a.p == b.p);
  s.simulation.seed += 1;
  safeqp::Simulate(s.BuildWorld(), *filter, s.simulation, &c);
  // Episodes happened (v^c differs from the plain go-to-goal command somewhere)
  // and another seed draws other angles.
  Scenario plain = LoadCircle8({"simulation.duration=8"});
  MemorySink d;
  safeqp::Simulate(plain.BuildWorld(), *filter, plain.simulation, &d);
  CHECK(a.v_c != d.v_c);
  CHECK(a.v_c != c.v_c);
  CHECK(ra.status == safeqp::RunStatus::kCompleted);
}

TEST_CASE("Liveness options: bad input is a located error", "[liveness][bad_input]") {
  const std::string head = R"(name: bad
safety: {D: 0.2, D_s: 0.4}
agents:
  - {name: a, position: [0, 0], command: {type: constant, velocity: [1, 0]}}
filters:
  - name: rprf
    type: rprf
)";
  struct Case {
    std::string text, path, part;
    int line;
  };
  const std::vector<Case> cases = {
      {head + "    braking: {release: sometimes}\n", "filters[0].braking.release", "when_feasible",
       8},
      {head + "    braking: {release: when_feasible, ramp: 0}\n", "filters[0].braking.ramp", "> 0",
       8},
      {head + "    braking: {release: when_feasible, ramp: -1}\n", "filters[0].braking.ramp", "> 0",
       8},
      {head + "simulation: {deadlock_breaking: {rule: right_hand, angle: 3.2}}\n",
       "simulation.deadlock_breaking.angle", "(0, pi)", 8},
      {head + "simulation: {deadlock_breaking: {rule: right_hand, angle: 0}}\n",
       "simulation.deadlock_breaking.angle", "(0, pi)", 8},
      {head + "simulation: {deadlock_breaking: {rule: left_hand}}\n",
       "simulation.deadlock_breaking.rule", "right_hand", 8},
  };
  for (const Case& c : cases) {
    const LoadResult r = safeqp::LoadScenarioString(c.text, "x.yaml");
    std::string msgs;
    for (const auto& e : r.errors) msgs += e.ToString() + "\n";
    INFO(c.text << "\n" << msgs);
    REQUIRE(r.errors.size() == 1);
    CHECK(r.errors[0].path == c.path);
    CHECK(r.errors[0].line == c.line);
    CHECK_THAT(r.errors[0].message, Catch::Matchers::Contains(c.part));
  }
}

TEST_CASE("Liveness options: run exits with code 2 on a bad ramp", "[liveness][bad_input][cli]") {
  Sandbox box;
  std::ofstream(box.work() / "bad.yaml") << R"(name: bad
safety: {D: 0.2, D_s: 0.4}
agents:
  - {name: a, position: [0, 0], command: {type: constant, velocity: [1, 0]}}
filters:
  - {name: rprf, type: rprf, braking: {release: when_feasible, ramp: 0}}
)";
  const Result r = box.Run({"run", "bad.yaml", "-o", "out.h5"});
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Matchers::Contains("bad.yaml:6:"));
  CHECK_THAT(r.err, Catch::Matchers::Contains("filters[0].braking.ramp"));
  CHECK_FALSE(fs::exists(box.work() / "out.h5"));
}

TEST_CASE("Braking release and deadlock breaking: culled and unculled engines agree bit for bit",
          "[liveness][braking][culling]") {
  const LoadResult r = safeqp::LoadScenarioFile(
      std::string(SAFEQP_SOURCE_DIR) + "/scenarios/more/circle32_liveness.yaml",
      {"simulation.duration=15"});
  REQUIRE(r.ok());
  Scenario s = r.scenario;
  REQUIRE(s.filters[2].braking.release == safeqp::BrakingRelease::kWhenFeasible);
  const auto filter = safeqp::SafetyFilter::Create(s.filters[2], 2);
  const SimWorld w = s.BuildWorld();
  MemorySink exact, none;
  s.simulation.culling.mode = safeqp::CullingConfig::Mode::kExact;
  const RunSummary se = safeqp::Simulate(w, *filter, s.simulation, &exact);
  s.simulation.culling.mode = safeqp::CullingConfig::Mode::kNone;
  const RunSummary sn = safeqp::Simulate(w, *filter, s.simulation, &none);
  REQUIRE(se.braked_agents > 0);  // braking, holds and releases happen
  CHECK(exact.v_star == none.v_star);
  CHECK(exact.v_c == none.v_c);
  CHECK(exact.d == none.d);
  CHECK(exact.status == none.status);
  CHECK(exact.p == none.p);
  CHECK(se.reached_goal == sn.reached_goal);
}

// ---------------------------------------------------------------------------
// keep_right (command.h): the right-hand bias before any jam.

TEST_CASE("keep_right: the bias is -angle min(1, W) with W from the neighbours ahead in range",
          "[liveness][command]") {
  safeqp::DeadlockBreaking b = KeepRight(0.8, 2.0);
  struct Case {
    std::vector<double> others;  // x, y of each neighbour; the agent is at the origin
    double W;                    // by hand: sum of cos^2 (1 - d / range)^2 over those ahead
  };
  const double c45 = std::sqrt(0.5);
  const std::vector<Case> cases = {
      {{1.0, 0.0}, 0.25},                        // straight ahead at range / 2
      {{-1.0, 0.0}, 0.0},                        // behind
      {{0.0, 1.0}, 0.0},                         // abeam: cos = 0
      {{2.5, 0.0}, 0.0},                         // beyond range
      {{c45, c45}, 0.5 * 0.25},                  // 45 degrees left, at 1 m
      {{c45, -c45}, 0.5 * 0.25},                 // 45 degrees right: the same weight
      {{0.5, 0.0, 0.5, 0.0}, 2 * 0.5625},        // two ahead at 0.5 m: W > 1, capped
      {{1.0, 0.0, -0.5, 0.0, 0.0, -1.0}, 0.25},  // only the one ahead counts
  };
  for (const Case& c : cases) {
    std::vector<double> pts = {0.0, 0.0};
    pts.insert(pts.end(), c.others.begin(), c.others.end());
    std::vector<int> ids;
    for (size_t j = 1; j < pts.size() / 2; ++j) ids.push_back(static_cast<int>(j));
    double v[2] = {2.0, 0.0};
    const double phi = safeqp::ApplyKeepRightBias(b, 2, 0, pts.data(), ids.data(),
                                                  static_cast<int>(ids.size()), v);
    const double expect = -0.8 * std::min(1.0, c.W);
    INFO("W = " << c.W);
    CHECK(phi == Approx(expect).margin(1e-15));
    CHECK(std::hypot(v[0], v[1]) == Approx(2.0));
    CHECK(std::atan2(v[1], v[0]) == Approx(expect).margin(1e-15));  // clockwise
  }
  // The bias turns with the command: heading +y, a neighbour at +y.
  const double pts[4] = {0.0, 0.0, 0.0, 1.0};
  const int id = 1;
  double v[2] = {0.0, 1.0};
  safeqp::ApplyKeepRightBias(b, 2, 0, pts, &id, 1, v);
  CHECK(std::atan2(v[1], v[0]) == Approx(M_PI / 2 - 0.2));
  // No command, or another rule: nothing.
  double z[2] = {0.0, 0.0};
  CHECK(safeqp::ApplyKeepRightBias(b, 2, 0, pts, &id, 1, z) == 0.0);
  b.rule = safeqp::DeadlockBreaking::Rule::kRightHand;
  double w[2] = {0.0, 1.0};
  CHECK(safeqp::ApplyKeepRightBias(b, 2, 0, pts, &id, 1, w) == 0.0);
  CHECK(w[0] == 0.0);
}

TEST_CASE("keep_right: v^c in a trace is the command turned by the bias over every point in range",
          "[liveness][command]") {
  // Every frame a control update (record_every 10 = dt_control / dt); `after`
  // longer than the run, so no stuck episode adds its rotation.
  Scenario s = [] {
    const LoadResult r = safeqp::LoadScenarioFile(
        std::string(SAFEQP_SOURCE_DIR) + "/scenarios/more/circle8_liveness.yaml",
        {"simulation.duration=6", "simulation.record_every=10",
         "simulation.deadlock_breaking={rule: keep_right, angle: 1.0, range: 1.5, after: 100}"});
    REQUIRE(r.ok());
    return r.scenario;
  }();
  Traced run;
  const auto filter = safeqp::SafetyFilter::Create(s.filters[1], 2);
  run.sum = safeqp::Simulate(s.BuildWorld(), *filter, s.simulation, &run.sink);
  const MemorySink& tr = run.sink;
  const int na = tr.info.num_agents;
  const size_t frames = tr.t.size() - 1;
  long biased = 0;
  for (size_t f = 0; f < frames; ++f) {
    const double* p = &tr.p[f * 2 * na];
    for (int i = 0; i < na; ++i) {
      double vc[2];
      s.agents[i].command.Evaluate(tr.t[f], &p[2 * i], vc);
      const double speed = std::hypot(vc[0], vc[1]);
      double W = 0.0;
      auto add = [&](double x, double y) {
        const double rx = x - p[2 * i], ry = y - p[2 * i + 1], d = std::hypot(rx, ry);
        const double c = (vc[0] * rx + vc[1] * ry) / (speed * d);
        if (d < 1.5 && c > 0) W += c * c * (1 - d / 1.5) * (1 - d / 1.5);
      };
      for (int j = 0; j < na; ++j) {
        if (j != i) add(p[2 * j], p[2 * j + 1]);
      }
      for (const auto& o : s.obstacles) add(o.position[0], o.position[1]);
      const double phi = -1.0 * std::min(1.0, W);
      const double ex = std::cos(phi) * vc[0] - std::sin(phi) * vc[1];
      const double ey = std::sin(phi) * vc[0] + std::cos(phi) * vc[1];
      INFO("t = " << tr.t[f] << ", agent " << i << ", W = " << W);
      REQUIRE(tr.v_c[(f * na + i) * 2] == Approx(ex).margin(1e-12));
      REQUIRE(tr.v_c[(f * na + i) * 2 + 1] == Approx(ey).margin(1e-12));
      if (W > 0.05) ++biased;
    }
  }
  CHECK(biased > 100);  // the case exercises the bias
}

TEST_CASE("keep_right: culled and unculled engines agree bit for bit",
          "[liveness][braking][culling]") {
  const LoadResult r = safeqp::LoadScenarioFile(
      std::string(SAFEQP_SOURCE_DIR) + "/scenarios/more/circle32_liveness.yaml",
      {"simulation.duration=12", "simulation.deadlock_breaking={rule: keep_right}"});
  REQUIRE(r.ok());
  Scenario s = r.scenario;
  const auto filter = safeqp::SafetyFilter::Create(s.filters[2], 2);
  const SimWorld w = s.BuildWorld();
  MemorySink exact, none;
  s.simulation.culling.mode = safeqp::CullingConfig::Mode::kExact;
  safeqp::Simulate(w, *filter, s.simulation, &exact);
  s.simulation.culling.mode = safeqp::CullingConfig::Mode::kNone;
  safeqp::Simulate(w, *filter, s.simulation, &none);
  CHECK(exact.v_star == none.v_star);
  CHECK(exact.v_c == none.v_c);
  CHECK(exact.status == none.status);
  CHECK(exact.p == none.p);
}

TEST_CASE("keep_right: run exits with code 2 on a range <= 0", "[liveness][bad_input][cli]") {
  Sandbox box;
  const std::string fixture =
      std::string(SAFEQP_SOURCE_DIR) + "/tests/fixtures/bad_sim/keep_right_range_zero.yaml";
  const Result r = box.Run({"run", fixture, "-o", "out.h5"});
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Matchers::Contains("keep_right_range_zero.yaml:17:"));
  CHECK_THAT(r.err, Catch::Matchers::Contains("simulation.deadlock_breaking.range"));
  CHECK_FALSE(fs::exists(box.work() / "out.h5"));
}
