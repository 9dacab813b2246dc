#include "safeqp/core/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "safeqp/core/actuation.h"
#include "safeqp/core/problem.h"

namespace safeqp {

const EnumNames<RandomParam::Kind>& RandomKindNames() {
  using K = RandomParam::Kind;
  static const EnumNames<K> names = {
      {"uniform", K::kUniform}, {"normal", K::kNormal}, {"log_uniform", K::kLogUniform}};
  return names;
}

const char* ToString(RandomParam::Kind k) { return EnumToString(RandomKindNames(), k); }

std::uint64_t Fnv1a(const std::string& s, std::uint64_t h) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

long SweepSpec::NumPoints() const {
  // Saturating: a product beyond LONG_MAX is LONG_MAX (the loader refuses it).
  long n = 1;
  auto times = [&n](long k) {
    if (n != 0 && __builtin_mul_overflow(n, k, &n)) n = std::numeric_limits<long>::max();
  };
  for (const SweepAxis& a : axes) times(static_cast<long>(a.size()));
  if (random_count > 0) times(random_count);
  return n;
}

std::vector<std::string> SweepSpec::ParameterPaths() const {
  std::vector<std::string> out;
  for (const SweepAxis& a : axes) out.insert(out.end(), a.paths.begin(), a.paths.end());
  for (const RandomParam& r : random) out.push_back(r.path);
  return out;
}

std::uint64_t PointSeed(std::uint64_t seed, long point) {
  return MixSeed(MixSeed(seed) ^ static_cast<std::uint64_t>(point)) & 0x7fffffffULL;
}

std::string SweepValueText(double v) { return FormatNumber(v, 17); }

std::vector<std::string> SweepSpec::Overrides(long point) const {
  std::vector<std::string> out;
  // Mixed radix, last axis fastest; the random axis is the last one.
  std::vector<long> index(axes.size() + (random_count > 0 ? 1 : 0));
  long rest = point;
  for (long k = static_cast<long>(index.size()) - 1; k >= 0; --k) {
    const long size =
        k < static_cast<long>(axes.size()) ? static_cast<long>(axes[k].size()) : random_count;
    index[k] = rest % size;
    rest /= size;
  }
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (std::size_t p = 0; p < axes[a].paths.size(); ++p) {
      out.push_back(axes[a].paths[p] + "=" + axes[a].values[p][index[a]]);
    }
  }
  if (random_count > 0) {
    // Each random sample has its own stream: mt19937_64 seeded from the sweep
    // seed and the sample index, uniform doubles from 53 bits, normals by
    // Box-Muller; so a sample is the same whatever else the sweep contains.
    std::mt19937_64 rng(MixSeed(seed ^ 0x5bd1e995ULL) + static_cast<std::uint64_t>(index.back()));
    auto uniform = [&]() { return (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0; };
    for (const RandomParam& r : random) {
      double v = 0.0;
      switch (r.kind) {
        case RandomParam::Kind::kUniform:
          v = r.a + (r.b - r.a) * uniform();
          break;
        case RandomParam::Kind::kLogUniform:
          v = std::exp(std::log(r.a) + (std::log(r.b) - std::log(r.a)) * uniform());
          break;
        case RandomParam::Kind::kNormal: {
          const double u1 = uniform(), u2 = uniform();
          v = r.a + r.b * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
          break;
        }
      }
      out.push_back(r.path + "=" + SweepValueText(v));
    }
  }
  return out;
}

std::vector<std::string> SweepSpec::ScenarioOverrides(long point) const {
  std::vector<std::string> out = base_sets;
  const std::vector<std::string> own = Overrides(point);
  out.insert(out.end(), own.begin(), own.end());
  return out;
}

std::uint64_t SweepSpec::Fingerprint() const {
  std::uint64_t h = Fnv1a(base_text, Fnv1a(text));
  for (const std::string& s : base_sets) h = Fnv1a(s + "\n", h);  // None: the plain sweep's.
  return h;
}

double Quantile(std::vector<double> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double pos = q * (values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - lo) * (values[hi] - values[lo]);
}

}  // namespace safeqp
