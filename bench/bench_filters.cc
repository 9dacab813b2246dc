// Micro-benchmarks of one safety-filter evaluation and of the bare QP.
//
//   BM_Rprf<Kind>       RPRF, Sec. VI-B parameters (n_p = 11), 2 obstacles at
//                       +-[0.5, 0.5]: constraint build + reshaping + QP +
//                       braking decision.
//   BM_QpRprfShape<Kind> SolveQp alone on the rows BM_Rprf builds (3 vars,
//                       n_p + 2 = 13 rows).
//   BM_Rp2<Kind>        RP with the same 2 obstacles.
//   BM_Rp20<Kind>       RP with 20 neighbours (two rows of 10 obstacles along
//                       the path).
//   BM_Conventional2<Kind>  the conventional QP with the same 2 obstacles.
// Kind:
//   Sequence  1000 positions along a Sec. VI-B-like path, from [-2, 2] to
//             [2, -2] through the gap between the obstacles, v^c = [2, -2];
//             the FilterState (warm start) is carried from point to point,
//             as in a simulation.
//   Random    1024 independent random positions in [-2, 2]^2 outside the
//             D-discs and commands |v^c| <= 3, each from a fresh FilterState
//             (cold start).
// Every iteration is one evaluation; the inputs are precomputed. Times are per
// evaluation. Braking is latched by RPRF: the benchmark clears the latch (not
// the warm start) so every iteration runs the full evaluation.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "safeqp/core/qp_solver.h"
#include "safeqp/core/safety_filter.h"

namespace {

using safeqp::FilterParams;
using safeqp::FilterResult;
using safeqp::FilterState;
using safeqp::FilterType;
using safeqp::FilterWorkspace;
using safeqp::SafetyFilter;

constexpr double kPi = 3.14159265358979323846;

// Sec. VI-B: D = 0.6, D_s = 0.65, delta = 100, alpha_V(s) = 0.75 s;
// RPRF c_K = 1, c_P = 2 sqrt 2, n_p = 11.
FilterParams SecVIB(FilterType type) {
  FilterParams p;
  p.type = type;
  p.barrier.D = 0.6;
  p.barrier.D_s = 0.65;
  p.barrier.alpha_c = 0.75;
  p.delta = 100.0;
  p.n_p = 11;
  p.c_K = 1.0;
  p.c_P = 2.0 * std::sqrt(2.0);
  return p;
}

struct Inputs {
  std::vector<double> neighbors;  // m x 2
  int m = 0;
  std::vector<double> p;   // N x 2
  std::vector<double> vc;  // N x 2
  int n = 0;
};

std::vector<double> TwoObstacles() { return {0.5, 0.5, -0.5, -0.5}; }

// Two rows of 10 obstacles flanking the path from [-2, 2] to [2, -2].
std::vector<double> TwentyObstacles() {
  std::vector<double> nb;
  for (int k = 0; k < 10; ++k) {
    const double s = -2.0 + 4.0 * k / 9.0;  // along the path direction
    for (double side : {-0.75, 0.75}) {
      // path point (s, -s), normal (1, 1)/sqrt2
      nb.push_back(s + side / std::sqrt(2.0));
      nb.push_back(-s + side / std::sqrt(2.0));
    }
  }
  return nb;
}

bool Outside(const std::vector<double>& nb, double x, double y, double D) {
  for (size_t j = 0; j + 1 < nb.size(); j += 2) {
    if (std::hypot(x - nb[j], y - nb[j + 1]) <= D) return false;
  }
  return true;
}

Inputs Sequence(std::vector<double> nb) {
  Inputs in;
  in.neighbors = std::move(nb);
  in.m = static_cast<int>(in.neighbors.size() / 2);
  in.n = 1000;
  for (int i = 0; i < in.n; ++i) {
    const double t = static_cast<double>(i) / (in.n - 1);
    in.p.push_back(-2.0 + 4.0 * t);
    in.p.push_back(2.0 - 4.0 * t);
    in.vc.push_back(2.0);
    in.vc.push_back(-2.0);
  }
  return in;
}

Inputs Random(std::vector<double> nb, double D) {
  Inputs in;
  in.neighbors = std::move(nb);
  in.m = static_cast<int>(in.neighbors.size() / 2);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  while (in.n < 1024) {
    const double x = -2.0 + 4.0 * u(rng), y = -2.0 + 4.0 * u(rng);
    if (!Outside(in.neighbors, x, y, D)) continue;
    const double s = 3.0 * std::sqrt(u(rng)), a = 2.0 * kPi * u(rng);
    in.p.push_back(x);
    in.p.push_back(y);
    in.vc.push_back(s * std::cos(a));
    in.vc.push_back(s * std::sin(a));
    ++in.n;
  }
  return in;
}

void RunFilter(benchmark::State& state, FilterType type, const Inputs& in, bool warm) {
  const std::unique_ptr<SafetyFilter> f = SafetyFilter::Create(SecVIB(type), 2);
  FilterWorkspace ws(in.m, static_cast<int>(f->basis().rows.rows()));
  FilterState fs;
  FilterResult r;
  long braking = 0;
  int i = 0;
  for (auto _ : state) {
    if (!warm) fs = FilterState();
    fs.braked = false;
    f->Evaluate(&in.p[2 * i], in.neighbors.data(), in.m, &in.vc[2 * i], &fs, &ws, &r);
    benchmark::DoNotOptimize(r);
    braking += r.status == safeqp::FilterStatus::kBraking;
    if (++i == in.n) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["braking_fraction"] =
      benchmark::Counter(static_cast<double>(braking) / static_cast<double>(state.iterations()));
}

// The RPRF QP rows (as the filter builds them) for every input.
struct QpSet {
  int rows = 0;
  std::vector<double> G, h, q;  // N x rows x 3, N x rows, N x 3
  int n = 0;
};

QpSet RprfRows(const Inputs& in) {
  const std::unique_ptr<SafetyFilter> f = SafetyFilter::Create(SecVIB(FilterType::kRprf), 2);
  FilterWorkspace ws(in.m, static_cast<int>(f->basis().rows.rows()));
  QpSet s;
  s.n = in.n;
  for (int i = 0; i < in.n; ++i) {
    FilterState fs;
    FilterResult r;
    f->Evaluate(&in.p[2 * i], in.neighbors.data(), in.m, &in.vc[2 * i], &fs, &ws, &r);
    s.rows = ws.rows;
    s.G.insert(s.G.end(), ws.G.begin(), ws.G.begin() + 3 * ws.rows);
    s.h.insert(s.h.end(), ws.h.begin(), ws.h.begin() + ws.rows);
    s.q.insert(s.q.end(), {in.vc[2 * i], in.vc[2 * i + 1], f->params().delta});
  }
  return s;
}

void RunQp(benchmark::State& state, const QpSet& s, bool warm) {
  safeqp::QpResult r;
  safeqp::ActiveSet prev;
  int i = 0;
  for (auto _ : state) {
    safeqp::SolveQp(3, s.rows, &s.G[3 * s.rows * i], &s.h[s.rows * i], &s.q[3 * i],
                    warm ? &prev : nullptr, &r);
    benchmark::DoNotOptimize(r);
    prev = r.active;
    if (++i == s.n) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

const Inputs& SeqTwo() {
  static const Inputs in = Sequence(TwoObstacles());
  return in;
}
const Inputs& RandTwo() {
  static const Inputs in = Random(TwoObstacles(), 0.6);
  return in;
}
const Inputs& SeqTwenty() {
  static const Inputs in = Sequence(TwentyObstacles());
  return in;
}
const Inputs& RandTwenty() {
  static const Inputs in = Random(TwentyObstacles(), 0.6);
  return in;
}

void BM_RprfSequence(benchmark::State& s) { RunFilter(s, FilterType::kRprf, SeqTwo(), true); }
void BM_RprfRandom(benchmark::State& s) { RunFilter(s, FilterType::kRprf, RandTwo(), false); }
void BM_QpRprfShapeSequence(benchmark::State& s) {
  static const QpSet set = RprfRows(SeqTwo());
  RunQp(s, set, true);
}
void BM_QpRprfShapeRandom(benchmark::State& s) {
  static const QpSet set = RprfRows(RandTwo());
  RunQp(s, set, false);
}
void BM_Rp2Sequence(benchmark::State& s) { RunFilter(s, FilterType::kRp, SeqTwo(), true); }
void BM_Rp2Random(benchmark::State& s) { RunFilter(s, FilterType::kRp, RandTwo(), false); }
void BM_Rp20Sequence(benchmark::State& s) { RunFilter(s, FilterType::kRp, SeqTwenty(), true); }
void BM_Rp20Random(benchmark::State& s) { RunFilter(s, FilterType::kRp, RandTwenty(), false); }
void BM_Conventional2Sequence(benchmark::State& s) {
  RunFilter(s, FilterType::kConventional, SeqTwo(), true);
}
void BM_Conventional2Random(benchmark::State& s) {
  RunFilter(s, FilterType::kConventional, RandTwo(), false);
}

BENCHMARK(BM_RprfSequence);
BENCHMARK(BM_RprfRandom);
BENCHMARK(BM_QpRprfShapeSequence);
BENCHMARK(BM_QpRprfShapeRandom);
BENCHMARK(BM_Rp2Sequence);
BENCHMARK(BM_Rp2Random);
BENCHMARK(BM_Rp20Sequence);
BENCHMARK(BM_Rp20Random);
BENCHMARK(BM_Conventional2Sequence);
BENCHMARK(BM_Conventional2Random);

}  // namespace

BENCHMARK_MAIN();
