// The many-agent engine (core/simulator.h phases, core/run_metrics.h,
// core/thread_pool.h): results bitwise the same for every thread count, exact
// culling against the unculled engine over whole runs, and the metrics
// observer on its own against a brute-force double loop over pairs.
#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "safeqp/core/actuation.h"
#include "safeqp/core/run_metrics.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/core/spatial_index.h"
#include "safeqp/core/thread_pool.h"

namespace {

using Eigen::VectorXd;
using safeqp::CommandSpec;
using safeqp::CullingConfig;
using safeqp::ExecutionOptions;
using safeqp::FilterParams;
using safeqp::FilterType;
using safeqp::MemorySink;
using safeqp::RunSummary;
using safeqp::SafetyFilter;
using safeqp::SimAgent;
using safeqp::SimulationConfig;
using safeqp::SimWorld;

// A crowd of `na` agents on a jittered grid of spacing `spacing` (m) with goals
// mirrored through the origin, `no` obstacles, ideal or first-order actuation.
SimWorld Crowd(int na, int no, int dim, double spacing, unsigned seed, bool lag) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.25, 0.25);
  SimWorld w;
  w.dim = dim;
  w.D = 0.2;
  const int side = static_cast<int>(std::ceil(std::pow(na, 1.0 / dim)));
  for (int i = 0; i < na; ++i) {
    SimAgent a;
    a.name = "a" + std::to_string(i);
    a.p0 = VectorXd(dim);
    int r = i;
    for (int k = 0; k < dim; ++k) {
      a.p0[k] = ((r % side) - 0.5 * (side - 1) + U(rng)) * spacing;
      r /= side;
    }
    a.command.type = CommandSpec::Type::kGotoGoal;
    a.command.goal = -a.p0;
    a.command.gain = 1.0;
    a.command.vmax = 1.0;
    a.command.tolerance = 0.05;
    if (lag) {
      a.model = safeqp::MakeFirstOrderModel(VectorXd::Constant(dim, 0.05));
    } else {
      a.model = safeqp::MakeIdealModel(dim);
    }
    a.z0 = VectorXd::Zero(a.model->state_dim());
    w.agents.push_back(a);
  }
  for (int o = 0; o < no; ++o) {
    w.obstacle_names.push_back("o" + std::to_string(o));
    for (int k = 0; k < dim; ++k) w.obstacles.push_back(3.0 * U(rng) * spacing);
  }
  return w;
}

FilterParams Filter(FilterType type, int dim) {
  FilterParams f;
  f.type = type;
  f.name = safeqp::ToString(type);
  f.barrier.D = 0.2;
  f.barrier.D_s = 0.4;
  f.barrier.alpha_c = 0.3;
  f.delta = 100;
  f.c_P = 1.0;
  if (dim == 3) {
    f.basis = safeqp::BasisType::kFibonacci;
    f.n_p = 13;
  }
  return f;
}

SimulationConfig Config(double duration, CullingConfig::Mode mode) {
  SimulationConfig c;
  c.dt = 0.01;
  c.dt_control = 0.01;
  c.duration = duration;
  c.culling.mode = mode;
  return c;
}

template <class T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void RequireSameTrace(const MemorySink& a, const MemorySink& b, bool same_culling = true) {
  CHECK(SameBits(a.t, b.t));
  CHECK(SameBits(a.p, b.p));
  CHECK(SameBits(a.v, b.v));
  CHECK(SameBits(a.v_star, b.v_star));
  CHECK(SameBits(a.v_c, b.v_c));
  CHECK(SameBits(a.d, b.d));
  CHECK(SameBits(a.z, b.z));
  CHECK(SameBits(a.status, b.status));
  CHECK(SameBits(a.active, b.active));
  CHECK(SameBits(a.min_distance, b.min_distance));
  const RunSummary &x = a.summary_, &y = b.summary_;
  CHECK(x.status == y.status);
  CHECK(x.min_distance_pair == y.min_distance_pair);
  CHECK(x.collision_pair == y.collision_pair);
  CHECK(SameBits(x.agent_max_vstar_rate, y.agent_max_vstar_rate));
  CHECK(SameBits(x.vstar_total_variation, y.vstar_total_variation));
  CHECK(std::memcmp(&x.mean_command_deviation, &y.mean_command_deviation, sizeof(double)) == 0);
  if (same_culling) {
    CHECK(x.culling_fallbacks == y.culling_fallbacks);
    CHECK(x.culling_mean_rows == y.culling_mean_rows);
  }
}

}  // namespace

TEST_CASE("ThreadPool::ParallelFor covers every index once in fixed blocks", "[engine]") {
  for (int threads : {1, 2, 3, 5}) {
    safeqp::ThreadPool pool(threads);
    for (int n : {0, 1, 2, 7, 100, 1001}) {
      std::vector<int> hits(n, 0), block(n, -1);
      for (int rep = 0; rep < 3; ++rep) {
        pool.ParallelFor(n, [&](int begin, int end, int b) {
          for (int i = begin; i < end; ++i) {
            ++hits[i];
            block[i] = b;
          }
        });
      }
      for (int i = 0; i < n; ++i) {
        INFO("threads " << threads << ", n " << n << ", i " << i);
        CHECK(hits[i] == 3);
        // Block b is [n b / T, n (b + 1) / T).
        const int T = n <= 1 ? 1 : pool.threads();
        const int b = block[i];
        CHECK(static_cast<long>(n) * b / T <= i);
        CHECK(i < static_cast<long>(n) * (b + 1) / T);
      }
    }
  }
}

TEST_CASE("ThreadPool::ParallelForDynamic covers every index once in its chunks", "[engine]") {
  for (int threads : {1, 2, 3, 5}) {
    safeqp::ThreadPool pool(threads);
    for (int chunk : {1, 7, 32}) {
      for (int n : {0, 1, 2, 7, 100, 1001}) {
        std::vector<int> hits(n, 0), thread(n, -1), first(n, -1);
        for (int rep = 0; rep < 3; ++rep) {
          pool.ParallelForDynamic(n, chunk, [&](int begin, int end, int b) {
            for (int i = begin; i < end; ++i) {
              ++hits[i];
              thread[i] = b;
              first[i] = begin;
            }
          });
        }
        for (int i = 0; i < n; ++i) {
          INFO("threads " << threads << ", chunk " << chunk << ", n " << n << ", i " << i);
          CHECK(hits[i] == 3);
          CHECK(thread[i] >= 0);
          CHECK(thread[i] < pool.threads());
          // Chunks tile each thread's block [n b / T, n (b + 1) / T) from its
          // start (one thread, or n <= chunk: [0, n) on the calling thread).
          const long T = n <= chunk ? 1 : pool.threads();
          int b = 0;
          while (static_cast<long>(n) * (b + 1) / T <= i) ++b;
          const int lo = static_cast<int>(static_cast<long>(n) * b / T);
          CHECK(first[i] == lo + (i - lo) / chunk * chunk);
        }
      }
    }
  }
}

TEST_CASE("Simulate gives bitwise the same trace and metrics for 1, 2 and 3 threads", "[engine]") {
  for (int dim : {2, 3}) {
    for (FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
      const SimWorld w = Crowd(dim == 2 ? 90 : 64, 3, dim, 1.0, 7u + dim, /*lag=*/true);
      const auto f = SafetyFilter::Create(Filter(type, dim), dim);
      REQUIRE(f);
      const SimulationConfig c = Config(0.6, CullingConfig::Mode::kExact);
      MemorySink one;
      Simulate(w, *f, c, &one, nullptr, ExecutionOptions{1});
      for (int threads : {2, 3}) {
        INFO("dim " << dim << ", filter " << f->params().name << ", threads " << threads);
        MemorySink other;
        Simulate(w, *f, c, &other, nullptr, ExecutionOptions{threads});
        RequireSameTrace(one, other);
      }
    }
  }
}

TEST_CASE("Simulate is bitwise the same for 1 and 2 threads where the tree is built in parallel",
          "[engine]") {
  // From KdTree::kParallelBuild points the tree's Build and Refit split their
  // halves over the pool's threads.
  // Also with steps between control updates (the pass then only observes and
  // integrates, its nearest points from tree queries), decimated recording and
  // keep_right (a radius query per evaluation).
  const int na = safeqp::KdTree::kParallelBuild + 88;
  const SimWorld w = Crowd(na, 3, 2, 1.0, 21u, /*lag=*/true);
  for (FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    const auto f = SafetyFilter::Create(Filter(type, 2), 2);
    REQUIRE(f);
    for (int variant = 0; variant < 2; ++variant) {
      INFO("filter " << f->params().name << ", variant " << variant);
      SimulationConfig c = Config(0.3, CullingConfig::Mode::kExact);
      if (variant == 1) {
        c.dt = 0.005;
        c.dt_control = 0.015;
        c.record_every = 2;
        c.deadlock_breaking.rule = safeqp::DeadlockBreaking::Rule::kKeepRight;
        c.deadlock_breaking.angle = 0.3;
        c.deadlock_breaking.range = 2.0;
        REQUIRE(c.Validate().empty());
      }
      MemorySink one, two;
      Simulate(w, *f, c, &one, nullptr, ExecutionOptions{1});
      Simulate(w, *f, c, &two, nullptr, ExecutionOptions{2});
      REQUIRE(one.summary_.status == safeqp::RunStatus::kCompleted);
      RequireSameTrace(one, two);
    }
  }
}

TEST_CASE("Simulate allocates nothing per step once its first steps are done", "[engine]") {
  // A run of 40 steps against one of 8: the 32 steps between them (control
  // updates, tree refits and rebuilds, the metrics) allocate only where
  // simulator.h allows it: a near cache refilled with more points than it
  // held before, and a new pair name longer than the string's inline buffer
  // (a few times here). A per-step allocation (the pass's closure on the heap,
  // as before it was made to fit std::function's buffer) adds at least 32.
  const int na = safeqp::KdTree::kParallelBuild + 88;
  const SimWorld w = Crowd(na, 3, 2, 1.0, 23u, /*lag=*/true);
  for (FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    const auto f = SafetyFilter::Create(Filter(type, 2), 2);
    REQUIRE(f);
    for (int threads : {1, 2}) {
      INFO("filter " << f->params().name << ", threads " << threads);
      long counts[2];
      int k = 0;
      for (double duration : {0.08, 0.4}) {
        SimulationConfig c = Config(duration, CullingConfig::Mode::kExact);
        safeqp_test::ScopedAllocationCount counter;
        const RunSummary sum = Simulate(w, *f, c, nullptr, nullptr, ExecutionOptions{threads});
        counts[k++] = counter.count();
        REQUIRE(sum.status == safeqp::RunStatus::kCompleted);
      }
      CHECK(counts[1] - counts[0] < 32);
    }
  }
}

TEST_CASE("Exact culling reproduces the unculled engine over whole runs", "[engine][culling]") {
  struct Case {
    int na, no, dim;
    double spacing;
  };
  for (const Case& k : {Case{60, 4, 2, 0.9}, Case{120, 0, 2, 1.4}, Case{40, 2, 3, 1.2}}) {
    for (FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
      const SimWorld w = Crowd(k.na, k.no, k.dim, k.spacing, 3u + k.na, /*lag=*/false);
      const auto f = SafetyFilter::Create(Filter(type, k.dim), k.dim);
      REQUIRE(f);
      MemorySink exact, all;
      const RunSummary se = Simulate(w, *f, Config(0.8, CullingConfig::Mode::kExact), &exact);
      const RunSummary sa = Simulate(w, *f, Config(0.8, CullingConfig::Mode::kNone), &all);
      INFO("N " << k.na << ", dim " << k.dim << ", filter " << f->params().name << ": "
                << se.culling_fallbacks << " of " << se.qp_evaluations
                << " evaluations needed the fallback, " << se.culling_mean_rows
                << " rows on average vs " << sa.culling_mean_rows);
      CHECK(se.culling_mean_rows < sa.culling_mean_rows);
      REQUIRE(exact.t.size() == all.t.size());
      CHECK(SameBits(exact.status, all.status));
      if (type == FilterType::kRprf) {
        // The reshaped rows are the same bits: so is everything else.
        RequireSameTrace(exact, all, /*same_culling=*/false);
      } else {
        // Same QP optimum up to the solver's tolerance (qp_solver.h: rows met to
        // 1e-12 relative at scale max(1, delta)), so traces agree to ~1e-9.
        double worst = 0.0;
        for (size_t q = 0; q < all.v_star.size(); ++q) {
          worst = std::max(worst, std::fabs(exact.v_star[q] - all.v_star[q]));
        }
        for (size_t q = 0; q < all.p.size(); ++q) {
          worst = std::max(worst, std::fabs(exact.p[q] - all.p[q]));
        }
        CHECK(worst < 1e-8);
        CHECK(se.collision == sa.collision);
        CHECK(se.min_distance == Approx(sa.min_distance).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("Exact culling reproduces the unculled engine at N = 500", "[engine][culling]") {
  for (FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    const SimWorld w = Crowd(500, 5, 2, 1.0, 11u, /*lag=*/true);
    const auto f = SafetyFilter::Create(Filter(type, 2), 2);
    MemorySink exact, all;
    Simulate(w, *f, Config(0.5, CullingConfig::Mode::kExact), &exact);
    Simulate(w, *f, Config(0.5, CullingConfig::Mode::kNone), &all);
    CHECK(SameBits(exact.status, all.status));
    double worst = 0.0;
    for (size_t q = 0; q < all.v_star.size(); ++q) {
      worst = std::max(worst, std::fabs(exact.v_star[q] - all.v_star[q]));
    }
    if (type == FilterType::kRprf) {
      CHECK(worst == 0.0);
    } else {
      CHECK(worst < 1e-8);
    }
  }
}

namespace {

// Brute-force pair minimum in (i, j) order, i an agent, j > i an agent or an obstacle.
struct PairMin {
  double d = std::numeric_limits<double>::infinity();
  int i = -1, j = -1;
};
PairMin BrutePairMin(const SimWorld& w, const std::vector<double>& p) {
  const int n = w.dim, na = static_cast<int>(w.agents.size());
  PairMin best;
  for (int i = 0; i < na; ++i) {
    for (int j = i + 1; j < na + w.num_obstacles(); ++j) {
      const double* q = j < na ? &p[j * n] : &w.obstacles[(j - na) * n];
      double d2 = 0.0;
      for (int a = 0; a < n; ++a) d2 += (p[i * n + a] - q[a]) * (p[i * n + a] - q[a]);
      if (std::sqrt(d2) < best.d) best = {std::sqrt(d2), i, j};
    }
  }
  return best;
}

}  // namespace

TEST_CASE("RunMetrics: distances, pairs and collision match a brute-force pair loop",
          "[engine][metrics]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  SimWorld w = Crowd(25, 3, 2, 1.0, 1u, false);
  const int na = 25, n = 2, no = 3;
  RunSummary sum;
  safeqp::RunMetrics m(w, 0.01, &sum);
  double expect_min = std::numeric_limits<double>::infinity();
  std::string expect_pair, expect_collision_pair;
  double expect_collision_t = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> p(na * n), v(na * n, 0.0), vs(na * n, 0.0), d2(na);
  std::vector<int> nearest(na);
  auto name = [&](int i, int j) {
    return w.agents[i].name + "-" +
           (j < na ? w.agents[j].name : "obstacle " + w.obstacle_names[j - na]);
  };
  for (int step = 0; step < 200; ++step) {
    for (double& x : p) x = U(rng);
    const bool recorded = step % 7 == 0;
    const double thr = m.Threshold(recorded);
    // Nearest within the threshold, brute force over agents and obstacles.
    for (int i = 0; i < na; ++i) {
      nearest[i] = -1;
      d2[i] = thr * thr;
      for (int j = 0; j < na + no; ++j) {
        if (j == i) continue;
        const double* q = j < na ? &p[j * n] : &w.obstacles[(j - na) * n];
        const double e =
            (p[i * n] - q[0]) * (p[i * n] - q[0]) + (p[i * n + 1] - q[1]) * (p[i * n + 1] - q[1]);
        if (e < d2[i]) {
          d2[i] = e;
          nearest[i] = j;
        }
      }
    }
    const double t = 0.01 * step;
    const double got = m.OnStep(t, p.data(), v.data(), vs.data(), d2.data(), nearest.data());
    const PairMin b = BrutePairMin(w, p);
    if (recorded) CHECK(got == Approx(b.d).epsilon(1e-15));
    if (b.d < expect_min) {
      expect_min = b.d;
      expect_pair = name(b.i, b.j);
    }
    if (b.d < w.D && std::isnan(expect_collision_t)) {
      expect_collision_t = t;
      expect_collision_pair = name(b.i, b.j);
    }
  }
  m.Finish(p.data());
  CHECK(sum.min_distance == Approx(expect_min).epsilon(1e-15));
  CHECK(sum.min_distance_pair == expect_pair);
  CHECK(sum.collision == !std::isnan(expect_collision_t));
  CHECK(sum.first_collision_time == expect_collision_t);
  CHECK(sum.collision_pair == expect_collision_pair);
}

TEST_CASE("RunMetrics: control figures follow SPEC section 6", "[engine][metrics]") {
  SimWorld w = Crowd(3, 0, 2, 1.0, 2u, false);
  RunSummary sum;
  const double dtc = 0.02;
  safeqp::RunMetrics m(w, dtc, &sum);
  // Agent 0 jumps by 0.3 then 0.4 (3-4-5), agent 1 stalls, agent 2 brakes at the 2nd update.
  const std::vector<std::vector<double>> vstar = {{1.0, 0.0, 0.01, 0.0, 1.0, 1.0},
                                                  {1.3, 0.0, 0.0, 0.01, 0.0, 0.0},
                                                  {1.3, 0.4, 0.0, 0.0, 0.0, 0.0}};
  const std::vector<double> vc = {1.0, 0.0, 1.0, 0.0, 1.0, 1.0};
  const std::vector<std::int8_t> st0 = {0, 0, 0}, st1 = {0, 0, 2};
  const std::vector<int> it = {1, 2, 3};
  for (int k = 0; k < 3; ++k) {
    m.OnControl(k * dtc, vstar[k].data(), vc.data(), (k == 0 ? st0 : st1).data(), it.data());
  }
  m.Finish(vstar[0].data());
  CHECK(sum.qp_evaluations == 9);
  CHECK(sum.qp_max_iterations == 3);
  CHECK(sum.qp_mean_iterations == Approx(2.0));
  CHECK(sum.status_counts[static_cast<int>(safeqp::FilterStatus::kBraking)] == 2);
  CHECK(sum.braking_time[2] == Approx(dtc));
  CHECK(std::isnan(sum.braking_time[0]));
  CHECK(sum.vstar_total_variation[0] == Approx(0.3 + 0.4));
  CHECK(sum.agent_max_vstar_rate[0] == Approx(0.4 / dtc));
  CHECK(sum.vstar_rate_peak_time[0] == Approx(2 * dtc));
  CHECK(sum.max_vstar_rate == Approx(std::max(0.4, std::sqrt(2.0)) / dtc));
  CHECK(sum.stall_time[1] == Approx(3 * dtc));  // |v*| = 0.01 < 0.05 |v^c| every update
  CHECK(sum.stall_time[0] == 0.0);
}

TEST_CASE("RunMetrics: per-agent parts split over partials in any order equal OnControl/OnStep",
          "[engine][metrics]") {
  // The engine runs ControlAgent / StepAgent on its threads, each into its own
  // partial, in whatever order the chunks were taken; the summary must be
  // bitwise that of the serial calls. Pair distances come from a coarse grid
  // so that ties (equal distances, and both ends of one pair) are frequent.
  const int na = 40, n = 2, no = 2;
  SimWorld w = Crowd(na, no, n, 1.0, 3u, false);
  const double dtc = 0.01;
  RunSummary serial, split;
  safeqp::RunMetrics ms(w, dtc, &serial), mp(w, dtc, &split);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> grid(-6, 6), pick(0, na + no - 1), parts(1, 4);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  std::vector<double> p(na * n), v(na * n), vs(na * n), vc(na * n), d2(na);
  std::vector<int> nearest(na), it(na), order(na);
  std::vector<std::int8_t> st(na);
  for (int k = 0; k < na; ++k) order[k] = k;
  int tied_steps = 0;  // steps whose minimum is reached by two different pairs
  for (int step = 0; step < 300; ++step) {
    const double t = step * dtc;
    const bool control = step % 3 != 2;
    for (int i = 0; i < na * n; ++i) {
      p[i] = 0.25 * grid(rng);
      v[i] = U(rng);
      vs[i] = step % 5 == 0 ? 0.0 : U(rng);
      vc[i] = U(rng);
    }
    for (int i = 0; i < na; ++i) {
      const int j = pick(rng);
      nearest[i] = j == i || step % 11 == 0 ? -1 : j;
      // Few values, scaled down every step: each step sets a new minimum, so
      // its pair (ties broken by pair order) is the one reported.
      d2[i] = (1.0 - step / 400.0) * (1 + std::abs(grid(rng) * grid(rng)) % 4);
      it[i] = grid(rng) + 6;
      st[i] = static_cast<std::int8_t>((grid(rng) + 6) % safeqp::kNumFilterStatuses);
    }
    double low = std::numeric_limits<double>::infinity();
    for (int i = 0; i < na; ++i) {
      if (nearest[i] >= 0) low = std::min(low, d2[i]);
    }
    std::vector<std::pair<int, int>> at_low;
    for (int i = 0; i < na; ++i) {
      if (nearest[i] >= 0 && d2[i] == low) {
        at_low.emplace_back(std::min(i, nearest[i]), std::max(i, nearest[i]));
      }
    }
    std::sort(at_low.begin(), at_low.end());
    tied_steps += std::unique(at_low.begin(), at_low.end()) - at_low.begin() > 1;
    if (control) ms.OnControl(t, vs.data(), vc.data(), st.data(), it.data());
    const double want = ms.OnStep(t, p.data(), v.data(), vs.data(), d2.data(), nearest.data());
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<safeqp::RunMetrics::StepPartial> part(parts(rng));
    if (control) mp.BeginControl(t);
    for (int k = 0; k < na; ++k) {
      const int i = order[k];
      safeqp::RunMetrics::StepPartial* q = &part[k % part.size()];
      if (control) mp.ControlAgent(i, &vs[i * n], &vc[i * n], st[i], it[i], q);
      mp.StepAgent(i, t, &p[i * n], &v[i * n], &vs[i * n], d2[i], nearest[i], q);
    }
    const int count = static_cast<int>(part.size());
    if (control) mp.EndControl(part.data(), count);
    const double got = mp.EndStep(t, part.data(), count);
    CHECK((got == want || (std::isnan(got) && std::isnan(want))));
    CHECK(split.min_distance_pair == serial.min_distance_pair);
  }
  ms.Finish(p.data());
  mp.Finish(p.data());
  CHECK(split.min_distance == serial.min_distance);
  CHECK(split.min_distance_time == serial.min_distance_time);
  CHECK(split.min_distance_pair == serial.min_distance_pair);
  CHECK(split.collision == serial.collision);
  CHECK(split.collision_pair == serial.collision_pair);
  CHECK(split.max_tracking_error == serial.max_tracking_error);
  CHECK(split.mean_command_deviation == serial.mean_command_deviation);
  CHECK(split.qp_evaluations == serial.qp_evaluations);
  CHECK(split.qp_mean_iterations == serial.qp_mean_iterations);
  CHECK(split.qp_max_iterations == serial.qp_max_iterations);
  CHECK(split.status_counts == serial.status_counts);
  CHECK(split.agent_max_vstar_rate == serial.agent_max_vstar_rate);
  CHECK(split.vstar_total_variation == serial.vstar_total_variation);
  CHECK(split.stall_time == serial.stall_time);
  CHECK(split.max_vstar_rate == serial.max_vstar_rate);
  CHECK(serial.qp_evaluations == 200L * na);
  CHECK(tied_steps > 50);  // the order of ties was exercised
}

TEST_CASE("BuildWorld shares a model between agents with equal deterministic specs only",
          "[engine]") {
  safeqp::Scenario sc;
  sc.dimension = 2;
  sc.simulation.dt = 0.001;
  sc.simulation.dt_control = 0.001;
  sc.simulation.duration = 0.2;
  safeqp::ActuationSpec crazyflie;
  crazyflie.type = safeqp::ActuationSpec::Type::kLinear;
  safeqp::CrazyflieModel(&crazyflie.A, &crazyflie.B, &crazyflie.C);
  safeqp::ActuationSpec lag;
  lag.type = safeqp::ActuationSpec::Type::kFirstOrder;
  lag.tau = VectorXd::Constant(2, 0.1);
  for (int k = 0; k < 6; ++k) {
    safeqp::AgentSpec a;
    a.name = "a" + std::to_string(k);
    a.position = VectorXd::Zero(2);
    a.position[0] = 1.5 * k;
    a.position[1] = 0.3 * (k % 2);
    a.command.type = CommandSpec::Type::kConstant;
    a.command.velocity = VectorXd::Zero(2);
    a.command.velocity[0] = k < 3 ? 1.0 : -1.0;
    a.actuation = k % 3 == 2 ? lag : crazyflie;
    sc.agents.push_back(a);
  }
  const SimWorld w = sc.BuildWorld();
  CHECK(w.agents[0].model.get() == w.agents[1].model.get());
  CHECK(w.agents[0].model.get() == w.agents[3].model.get());
  CHECK(w.agents[2].model.get() == w.agents[5].model.get());
  CHECK(w.agents[0].model.get() != w.agents[2].model.get());
  // Sharing changes no number: the same run with one model object per agent.
  SimWorld own = w;
  for (size_t i = 0; i < own.agents.size(); ++i) {
    own.agents[i].model = sc.agents[i].actuation.Build(2, safeqp::MixSeed(sc.simulation.seed + i));
  }
  CHECK(own.agents[0].model.get() != own.agents[1].model.get());
  const auto f = SafetyFilter::Create(Filter(FilterType::kRprf, 2), 2);
  REQUIRE(f);
  MemorySink shared_trace, own_trace;
  Simulate(w, *f, sc.simulation, &shared_trace);
  Simulate(own, *f, sc.simulation, &own_trace);
  RequireSameTrace(shared_trace, own_trace);
  // An uncertain spec draws per agent: no sharing.
  for (safeqp::AgentSpec& a : sc.agents) a.actuation.time_scale_sigma = 0.1;
  const SimWorld drawn = sc.BuildWorld();
  CHECK(drawn.agents[0].model.get() != drawn.agents[1].model.get());
}
