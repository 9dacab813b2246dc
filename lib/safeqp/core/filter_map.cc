#include "safeqp/core/filter_map.h"

#include <algorithm>
#include <cmath>

namespace safeqp {

namespace {
bool Usable(std::int8_t s) { return s == static_cast<std::int8_t>(FilterStatus::kOk); }
}  // namespace

FilterMap EvaluateMap(const SafetyFilter& filter, const GridSpec& grid,
                      const std::vector<double>& neighbors, const std::array<double, 2>& v_c) {
  FilterMap map;
  map.grid = grid;
  const int nx = grid.nx, ny = grid.ny;
  const int m = static_cast<int>(neighbors.size() / 2);
  const double D = filter.params().barrier.D;
  map.x.resize(nx);
  map.y.resize(ny);
  for (int i = 0; i < nx; ++i) {
    map.x[i] = nx == 1 ? grid.x_min : grid.x_min + (grid.x_max - grid.x_min) * i / (nx - 1);
  }
  for (int i = 0; i < ny; ++i) {
    map.y[i] = ny == 1 ? grid.y_min : grid.y_min + (grid.y_max - grid.y_min) * i / (ny - 1);
  }
  const size_t cells = static_cast<size_t>(nx) * ny;
  map.v_star.assign(cells * 2, 0.0);
  map.speed.assign(cells, 0.0);
  map.d.assign(cells, 0.0);
  map.status.assign(cells, 0);
  map.active.assign(cells * kMaxQpVars, -1);
  map.outside.assign(cells, 1);

  FilterWorkspace ws(m, filter.basis().rows.rows());
  FilterResult res;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const size_t c = static_cast<size_t>(iy) * nx + ix;
      const double p[2] = {map.x[ix], map.y[iy]};
      for (int j = 0; j < m; ++j) {
        if (std::hypot(p[0] - neighbors[2 * j], p[1] - neighbors[2 * j + 1]) < D)
          map.outside[c] = 0;
      }
      FilterState state;
      filter.Evaluate(p, neighbors.data(), m, v_c.data(), &state, &ws, &res);
      map.v_star[2 * c] = res.v_star[0];
      map.v_star[2 * c + 1] = res.v_star[1];
      map.speed[c] = std::hypot(res.v_star[0], res.v_star[1]);
      map.d[c] = res.d;
      map.status[c] = static_cast<std::int8_t>(res.status);
      for (int k = 0; k < res.active.size; ++k)
        map.active[c * kMaxQpVars + k] = res.active.index[k];
      if (map.outside[c] && res.status == FilterStatus::kBraking) ++map.braking_outside;
    }
  }
  // Lipschitz figure over 4-neighbour pairs.
  map.spacing = std::numeric_limits<double>::infinity();
  if (nx > 1) map.spacing = std::min(map.spacing, (grid.x_max - grid.x_min) / (nx - 1));
  if (ny > 1) map.spacing = std::min(map.spacing, (grid.y_max - grid.y_min) / (ny - 1));
  auto consider = [&](size_t a, size_t b, int ixa, int iya, int ixb, int iyb) {
    if (!map.outside[a] || !map.outside[b] || !Usable(map.status[a]) || !Usable(map.status[b])) {
      return;
    }
    const double dv = std::hypot(map.v_star[2 * a] - map.v_star[2 * b],
                                 map.v_star[2 * a + 1] - map.v_star[2 * b + 1]);
    const double dp = std::hypot(map.x[ixa] - map.x[ixb], map.y[iya] - map.y[iyb]);
    const double L = dv / dp;
    if (L > map.lipschitz) {
      map.lipschitz = L;
      map.lipschitz_p = {map.x[ixa], map.y[iya]};
      map.lipschitz_q = {map.x[ixb], map.y[iyb]};
    }
  };
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const size_t c = static_cast<size_t>(iy) * nx + ix;
      if (ix + 1 < nx) consider(c, c + 1, ix, iy, ix + 1, iy);
      if (iy + 1 < ny) consider(c, c + nx, ix, iy, ix, iy + 1);
    }
  }
  return map;
}

std::vector<std::array<double, 2>> ClipHalfPlanes(const std::vector<std::array<double, 3>>& planes,
                                                  double box) {
  std::vector<std::array<double, 2>> poly = {{-box, -box}, {box, -box}, {box, box}, {-box, box}};
  std::vector<std::array<double, 2>> next;
  for (const auto& pl : planes) {
    next.clear();
    const size_t nv = poly.size();
    for (size_t i = 0; i < nv; ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % nv];
      const double fa = pl[0] * a[0] + pl[1] * a[1] - pl[2];
      const double fb = pl[0] * b[0] + pl[1] * b[1] - pl[2];
      if (fa <= 0) next.push_back(a);
      if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
        const double t = fa / (fa - fb);
        next.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
      }
    }
    poly.swap(next);
    if (poly.empty()) break;
  }
  return poly;
}

FeasibleSet ComputeFeasibleSet(const SafetyFilter& filter, const std::array<double, 2>& p,
                               const std::vector<double>& neighbors,
                               const std::array<double, 2>& v_c, double box) {
  FeasibleSet fs;
  const int m = static_cast<int>(neighbors.size() / 2);
  FilterWorkspace ws(m, filter.basis().rows.rows());
  FilterState state;
  filter.Evaluate(p.data(), neighbors.data(), m, v_c.data(), &state, &ws, &fs.result);
  const bool relaxed = filter.params().type != FilterType::kConventional;
  const int nv = filter.num_vars();
  // Constraint rows exclude the two bound rows of d (relaxed filters).
  const int rows = relaxed ? std::max(ws.rows - 2, 0) : ws.rows;
  const double d = fs.result.d;
  for (int k = 0; k < rows; ++k) {
    const double* g = ws.G.data() + k * nv;
    const double c = ws.h[k] - (relaxed ? g[2] * d : 0.0);
    fs.lines.push_back({g[0], g[1], c});
  }
  fs.vertices = ClipHalfPlanes(fs.lines, box);
  return fs;
}

}  // namespace safeqp
