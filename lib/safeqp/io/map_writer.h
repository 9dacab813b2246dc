// HDF5 maps of v*(p) over a grid (the layout `safeqp map` documents).
//
//   /                      attrs: safeqp_version, scenario_name, scenario (text), source
//   /neighbors             (m, 2) positions held fixed (other agents, obstacles), m
//   /<filter>/x, /y        (nx), (ny) grid coordinates, m
//   /<filter>/v_star       (ny, nx, 2) float64, m/s
//   /<filter>/speed        (ny, nx) float64 |v*|, m/s
//   /<filter>/d            (ny, nx) float64 relaxation parameter d_i, 1
//   /<filter>/status       (ny, nx) int8 FilterStatus (as in the trace), 1
//   /<filter>/active       (ny, nx, 4) int32 QP row indices (-1 padded), 1
//   /<filter>/outside      (ny, nx) uint8: 1 where every neighbour is at least D away, 1
//   /<filter> attrs        type, D, D_s, alpha_c, delta, v_c, lipschitz (1/s), lipschitz_p,
//                          lipschitz_q, spacing (m), braking_outside, [n_p, c_A, c_K, c_P]
//   /<filter>/feasible_set (when map.feasible_sets_at is given) point (m), v_star (m/s),
//                          vertices (k, 2; m/s), lines (r, 3: g_x, g_y, c of g.v <= c; 1, 1,
//                          m/s); attrs d, status
// Every dataset carries a `units` attribute (SI, "1" when dimensionless).
#ifndef SAFEQP_IO_MAP_WRITER_H_
#define SAFEQP_IO_MAP_WRITER_H_

#include <array>
#include <string>
#include <vector>

#include "safeqp/core/scenario.h"

namespace safeqp {

/// Figures of one filter's map. Plain value type.
struct MapSummary {
  std::string name;
  FilterType type = FilterType::kRp;
  double lipschitz = 0;  ///< max |dv*| / |dp| over grid neighbours, 1/s.
  std::array<double, 2> lipschitz_p{}, lipschitz_q{};  ///< The pair attaining it, m.
  double spacing = 0;                                  ///< Grid spacing, m.
  int braking_outside = 0;                             ///< Braking cells outside the D-discs.
  bool has_feasible_set = false;
  double feasible_d = 0;
  int feasible_vertices = 0;
};

/// Evaluates the maps of `filters` (filters of `s`) on the scenario's grid
/// (s.map) for agent s.map.agent and writes the layout above to `path`
/// (H5Writer: temporary name, renamed when complete). False with *error when
/// the file cannot be written. Not thread-safe (HDF5).
bool WriteMaps(const Scenario& s, const std::vector<const FilterParams*>& filters,
               const std::string& path, std::vector<MapSummary>* out, std::string* error);

}  // namespace safeqp

#endif  // SAFEQP_IO_MAP_WRITER_H_
