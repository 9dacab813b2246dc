// Parameter sweeps: a base scenario, axes over scenario fields, and the
// enumeration of runs. Plain value types and pure functions; no YAML.
//
// A sweep's points are the Cartesian product of its axes (the last axis
// varies fastest). An axis sets one or more field paths together (several
// paths = zipped axes, all with the same number of values); a random block is
// one axis of `count` samples. Each point is run once per selected filter:
//   run r = point * num_filters + filter.
// Every point has its own seed, PointSeed(sweep seed, point), which becomes
// the scenario's simulation.seed, so all filters of a point see the same
// actuation uncertainty, and a run's result does not depend on which thread
// ran it, in which order, or in which shard.
#ifndef SAFEQP_CORE_SWEEP_H_
#define SAFEQP_CORE_SWEEP_H_

#include <cstdint>
#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"

namespace safeqp {

/// Distribution of a random sweep parameter.
struct RandomParam {
  enum class Kind { kUniform, kNormal, kLogUniform };
  std::string path;
  Kind kind = Kind::kUniform;
  double a = 0, b = 1;  ///< uniform / log_uniform: [a, b]; normal: mean a, std b.
};
/// The kinds as sweep files spell them (each a key of a random parameter):
/// "uniform", "normal", "log_uniform".
const EnumNames<RandomParam::Kind>& RandomKindNames();
const char* ToString(RandomParam::Kind k);

/// One axis: `paths` set together to `values[path][k]` at index k (YAML text).
struct SweepAxis {
  std::vector<std::string> paths;
  std::vector<std::vector<std::string>> values;  ///< paths.size() x size()
  std::size_t size() const { return values.empty() ? 0 : values[0].size(); }
};

/// A whole sweep as read from its file.
struct SweepSpec {
  std::string source_path;  ///< The sweep file.
  std::string text;         ///< Its text (part of the sweep's identity).
  std::string base_path;    ///< The base scenario file (resolved).
  std::string base_text;    ///< Its text.
  std::uint64_t seed = 1;
  std::vector<std::string> filters;  ///< Filter names; empty = every filter of the base.
  std::vector<SweepAxis> axes;
  long random_count = 0;
  std::vector<RandomParam> random;  ///< Sampled per random index, independent per point.
  /// "PATH=VALUE" overrides of the base scenario for every point (`sweep --set`),
  /// applied before the point's own; never a path of an axis.
  std::vector<std::string> base_sets;

  /// Number of points (product of axis sizes; random_count counts as an axis),
  /// saturating at LONG_MAX.
  long NumPoints() const;
  /// Parameter paths in column order (every axis path, then every random path).
  std::vector<std::string> ParameterPaths() const;
  /// The "PATH=VALUE" overrides of point `point` (same order as ParameterPaths()).
  std::vector<std::string> Overrides(long point) const;
  /// What point `point` loads the base scenario with: base_sets, then Overrides(point).
  std::vector<std::string> ScenarioOverrides(long point) const;
  /// A 64-bit identity of the sweep (its text, its base scenario's text, base_sets):
  /// result files of different sweeps are never mixed.
  std::uint64_t Fingerprint() const;
};

/// The text a sweep gives a numeric value ("%.17g": reads back to the same
/// double); part of each point's overrides, so of the journal's identity.
std::string SweepValueText(double v);

/// Seed of point `point` of a sweep with seed `seed`; in [0, 2^31).
std::uint64_t PointSeed(std::uint64_t seed, long point);

/// Shard K of N (1 <= K <= N): runs r with r % N == K - 1.
struct Shard {
  int k = 1, n = 1;
  bool Contains(long run) const { return run % n == k - 1; }
};

/// Quantile q in [0, 1] of values (linear interpolation; NaNs ignored; NaN if none).
double Quantile(std::vector<double> values, double q);

/// FNV-1a 64-bit hash of a byte string.
std::uint64_t Fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ULL);

}  // namespace safeqp

#endif  // SAFEQP_CORE_SWEEP_H_
