// Static evaluation of a filter over a grid of positions of one agent (the
// paper's Figures for Examples 2 and 3), the map Lipschitz figure of SPEC
// section 6, and feasible sets in v*-space (the paper's reshaping figure).
#ifndef SAFEQP_CORE_FILTER_MAP_H_
#define SAFEQP_CORE_FILTER_MAP_H_

#include <array>
#include <cstdint>
#include <vector>

#include "safeqp/core/safety_filter.h"

namespace safeqp {

/// A rectangular grid of 2-D positions: x in [x_min, x_max] with nx points, y likewise.
struct GridSpec {
  double x_min = -1.0, x_max = 1.0;
  int nx = 101;
  double y_min = -1.0, y_max = 1.0;
  int ny = 101;
};

/// Filter outputs on a grid; arrays are row-major [iy][ix].
struct FilterMap {
  GridSpec grid;
  std::vector<double> x, y;           ///< Grid coordinates (nx, ny).
  std::vector<double> v_star;         ///< ny x nx x 2, m/s.
  std::vector<double> speed;          ///< |v*|, ny x nx.
  std::vector<double> d;              ///< d_i, ny x nx.
  std::vector<std::int8_t> status;    ///< FilterStatus, ny x nx.
  std::vector<std::int32_t> active;   ///< ny x nx x kMaxQpVars row indices, -1 padded.
  std::vector<std::uint8_t> outside;  ///< 1 where |p - p_j| >= D for every neighbour.
  /// max |v*(p) - v*(q)| / |p - q| over 4-neighbours p, q both outside the
  /// D-discs and both with status ok; 1/m. RPRF's braking cells (v* = 0 by
  /// the latch rule, which the Lipschitz claim for t < T_i does not cover) are
  /// excluded and counted in braking_outside.
  double lipschitz = 0.0;
  std::array<double, 2> lipschitz_p{}, lipschitz_q{};  ///< Where it occurs.
  double spacing = 0.0;                                ///< min(dx, dy), m.
  int braking_outside = 0;  ///< Cells outside the D-discs with status braking.
};

/// Evaluates `filter` (2-D) at every grid position of the agent, with the
/// given neighbours (m x 2 row-major) and command, each point from a fresh
/// FilterState (no braking latch carried between points).
FilterMap EvaluateMap(const SafetyFilter& filter, const GridSpec& grid,
                      const std::vector<double>& neighbors, const std::array<double, 2>& v_c);

/// A filter's feasible set in v*-space at its own solution's d_i (2-D).
struct FeasibleSet {
  FilterResult result;
  /// Vertices of {v : G_v v <= h - G_d d} within the box |v|_inf <= box, in order.
  std::vector<std::array<double, 2>> vertices;
  /// The constraint lines g_k . v = c_k (one per non-bound row): [g_x, g_y, c].
  std::vector<std::array<double, 3>> lines;
};

/// Feasible set of `filter` at position p (2-D) with the given neighbours.
FeasibleSet ComputeFeasibleSet(const SafetyFilter& filter, const std::array<double, 2>& p,
                               const std::vector<double>& neighbors,
                               const std::array<double, 2>& v_c, double box);

/// Intersection of half-planes a . v <= c ({a_x, a_y, c}) with the square
/// |v|_inf <= box, as an ordered vertex list (empty when the intersection is).
std::vector<std::array<double, 2>> ClipHalfPlanes(const std::vector<std::array<double, 3>>& planes,
                                                  double box);

}  // namespace safeqp

#endif  // SAFEQP_CORE_FILTER_MAP_H_
