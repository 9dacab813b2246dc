// KdTree (core/spatial_index.h) against brute force.
//
// Every expected answer is computed here by scanning all points:
//   RadiusQuery(q, r2, exclude)  = sorted {id != exclude : |x_id - q|^2 <= r2},
//   Nearest(q, exclude, bound2)  = argmin over {id != exclude : |x_id - q|^2 < bound2}
//                                  of |x_id - q|^2, ties to the smallest id; -1 if empty,
// with |x - q|^2 summed over the axes in order as (x_a - q_a)^2, the formula the
// header promises, so boundary and tie cases are decided on the same bits.
// Point sets: uniform, on a small integer lattice (exact duplicates and exact
// distance ties), collinear (on a line through the origin with integer steps),
// and clustered; sizes around the leaf size and 1000, in 2-D and 3-D.
// Fixed-seed std::mt19937_64 generators.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "safeqp/core/spatial_index.h"
#include "safeqp/core/thread_pool.h"

namespace {

using safeqp::KdTree;

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Layout { kUniform, kLattice, kCollinear, kClustered };

const char* Name(Layout l) {
  switch (l) {
    case Layout::kUniform:
      return "uniform";
    case Layout::kLattice:
      return "lattice (duplicates, ties)";
    case Layout::kCollinear:
      return "collinear";
    case Layout::kClustered:
      return "clustered";
  }
  return "?";
}

std::vector<double> MakePoints(std::mt19937_64& rng, int num, int dim, Layout layout) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::uniform_int_distribution<int> lattice(-2, 2);
  std::normal_distribution<double> g(0.0, 0.05);
  std::vector<double> pts(static_cast<size_t>(num) * dim);
  double dir[3] = {1.0, -2.0, 0.5};
  std::vector<double> centers(3 * 4);
  for (double& c : centers) c = u(rng);
  for (int i = 0; i < num; ++i) {
    double* x = &pts[static_cast<size_t>(i) * dim];
    switch (layout) {
      case Layout::kUniform:
        for (int a = 0; a < dim; ++a) x[a] = u(rng);
        break;
      case Layout::kLattice:
        for (int a = 0; a < dim; ++a) x[a] = lattice(rng);
        break;
      case Layout::kCollinear: {
        const int t = std::uniform_int_distribution<int>(-20, 20)(rng);
        for (int a = 0; a < dim; ++a) x[a] = t * dir[a];
        break;
      }
      case Layout::kClustered: {
        const int c = std::uniform_int_distribution<int>(0, 3)(rng);
        for (int a = 0; a < dim; ++a) x[a] = centers[3 * c + a] + g(rng);
        break;
      }
    }
  }
  return pts;
}

double Dist2(const double* x, const double* q, int dim) {
  double d2 = 0.0;
  for (int a = 0; a < dim; ++a) d2 += (x[a] - q[a]) * (x[a] - q[a]);
  return d2;
}

std::vector<int> BruteRadius(const std::vector<double>& pts, int dim, const double* q, double r2,
                             int exclude) {
  std::vector<int> out;
  const int num = static_cast<int>(pts.size()) / dim;
  for (int id = 0; id < num; ++id) {
    if (id != exclude && Dist2(&pts[static_cast<size_t>(id) * dim], q, dim) <= r2) {
      out.push_back(id);
    }
  }
  return out;
}

int BruteNearest(const std::vector<double>& pts, int dim, const double* q, int exclude,
                 double bound2, double* d2_out) {
  const int num = static_cast<int>(pts.size()) / dim;
  int best = -1;
  double best2 = kInf;
  for (int id = 0; id < num; ++id) {
    if (id == exclude) continue;
    const double d2 = Dist2(&pts[static_cast<size_t>(id) * dim], q, dim);
    if (!(d2 < bound2)) continue;
    if (best < 0 || d2 < best2) {  // strict: the first (smallest) id wins ties
      best = id;
      best2 = d2;
    }
  }
  if (best >= 0) *d2_out = best2;
  return best;
}

// Queries for a point set: every point itself (excluded and not), random
// points, and a point far outside.
std::vector<std::vector<double>> MakeQueries(std::mt19937_64& rng, const std::vector<double>& pts,
                                             int dim, int random_count) {
  std::vector<std::vector<double>> qs;
  const int num = static_cast<int>(pts.size()) / dim;
  const int stride = std::max(1, num / 60);
  for (int id = 0; id < num; id += stride) {
    qs.emplace_back(pts.begin() + static_cast<long>(id) * dim,
                    pts.begin() + static_cast<long>(id + 1) * dim);
  }
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (int k = 0; k < random_count; ++k) {
    std::vector<double> q(dim);
    for (double& c : q) c = u(rng);
    qs.push_back(q);
  }
  qs.push_back(std::vector<double>(dim, 100.0));
  return qs;
}

std::string Describe(const std::vector<double>& q) {
  std::ostringstream os;
  os.precision(17);
  os << "q = [";
  for (size_t a = 0; a < q.size(); ++a) os << (a ? ", " : "") << q[a];
  os << "]";
  return os.str();
}

// Structural invariants: ids a permutation, Point(slot) the caller's point,
// tight boxes, children partitioning the parent's range, small leaves.
void CheckStructure(const KdTree& tree, const std::vector<double>& pts, int dim) {
  const int num = static_cast<int>(pts.size()) / dim;
  REQUIRE(tree.size() == num);
  REQUIRE(tree.dim() == dim);
  REQUIRE(tree.empty() == (num == 0));
  std::vector<int> seen(num, 0);
  for (int s = 0; s < num; ++s) {
    const int id = tree.Id(s);
    REQUIRE(id >= 0);
    REQUIRE(id < num);
    ++seen[id];
    for (int a = 0; a < dim; ++a)
      REQUIRE(tree.Point(s)[a] == pts[static_cast<size_t>(id) * dim + a]);
  }
  for (int c : seen) REQUIRE(c == 1);
  if (num == 0) return;
  std::vector<int> stack = {0};
  int leaf_points = 0;
  while (!stack.empty()) {
    const KdTree::Node& nd = tree.node(stack.back());
    stack.pop_back();
    REQUIRE(nd.begin < nd.end);
    for (int a = 0; a < dim; ++a) {
      double lo = kInf, hi = -kInf;
      for (int s = nd.begin; s < nd.end; ++s) {
        lo = std::min(lo, tree.Point(s)[a]);
        hi = std::max(hi, tree.Point(s)[a]);
      }
      REQUIRE(nd.lo[a] == lo);
      REQUIRE(nd.hi[a] == hi);
    }
    // The ball and (2-D) the oriented box hold every point, computed in long
    // double from the points themselves.
    const long double e0 = nd.e[0], e1 = nd.e[1];
    if (dim == 2) REQUIRE(std::fabs(static_cast<double>(e0 * e0 + e1 * e1) - 1.0) < 1e-15);
    for (int s = nd.begin; s < nd.end; ++s) {
      long double d2 = 0.0L, u = 0.0L, v = 0.0L;
      for (int a = 0; a < dim; ++a) {
        const long double d = static_cast<long double>(tree.Point(s)[a]) - nd.c[a];
        d2 += d * d;
      }
      REQUIRE(std::sqrt(d2) <= static_cast<long double>(nd.rad));
      if (dim != 2) continue;
      const long double dx = static_cast<long double>(tree.Point(s)[0]) - nd.c[0];
      const long double dy = static_cast<long double>(tree.Point(s)[1]) - nd.c[1];
      u = dx * e0 + dy * e1;
      v = -dx * e1 + dy * e0;
      REQUIRE(u >= nd.olo[0]);
      REQUIRE(u <= nd.ohi[0]);
      REQUIRE(v >= nd.olo[1]);
      REQUIRE(v <= nd.ohi[1]);
    }
    if (nd.left < 0) {
      REQUIRE(nd.right < 0);
      REQUIRE(nd.end - nd.begin <= KdTree::kLeafSize);
      leaf_points += nd.end - nd.begin;
      continue;
    }
    REQUIRE(nd.right >= 0);
    const KdTree::Node& l = tree.node(nd.left);
    const KdTree::Node& r = tree.node(nd.right);
    REQUIRE(l.begin == nd.begin);
    REQUIRE(l.end == r.begin);
    REQUIRE(r.end == nd.end);
    stack.push_back(nd.left);
    stack.push_back(nd.right);
  }
  REQUIRE(leaf_points == num);
}

void CheckQueries(const KdTree& tree, const std::vector<double>& pts, int dim,
                  std::mt19937_64& rng) {
  const int num = static_cast<int>(pts.size()) / dim;
  std::uniform_real_distribution<double> ur(0.0, 4.0);
  for (const std::vector<double>& q : MakeQueries(rng, pts, dim, 30)) {
    INFO(Describe(q));
    // Radii: 0 (coincident points only), random, exactly the squared distance
    // of some points (inclusive boundary), and infinity.
    std::vector<double> radii2 = {0.0, ur(rng), ur(rng) * ur(rng), kInf};
    for (int k = 0; k < std::min(num, 3); ++k) {
      const int id = std::uniform_int_distribution<int>(0, num - 1)(rng);
      radii2.push_back(Dist2(&pts[static_cast<size_t>(id) * dim], q.data(), dim));
    }
    std::vector<int> excludes = {-1};
    if (num > 0) excludes.push_back(std::uniform_int_distribution<int>(0, num - 1)(rng));
    for (int id = 0; id < num; ++id) {
      if (Dist2(&pts[static_cast<size_t>(id) * dim], q.data(), dim) == 0.0) {
        excludes.push_back(id);  // the query point itself
        break;
      }
    }
    for (const int ex : excludes) {
      for (const double r2 : radii2) {
        INFO("r2 = " << r2 << ", exclude = " << ex);
        const std::vector<int> want = BruteRadius(pts, dim, q.data(), r2, ex);
        // RadiusQuery appends: the prefix already in `out` stays as it is.
        std::vector<int> got = {-7, 12345};
        tree.RadiusQuery(q.data(), r2, ex, &got);
        REQUIRE(got.size() == want.size() + 2);
        REQUIRE(got[0] == -7);
        REQUIRE(got[1] == 12345);
        got.erase(got.begin(), got.begin() + 2);
        REQUIRE(got == want);
      }
      // Bounds: none, random, exactly the nearest squared distance (strict:
      // that point no longer qualifies), and just above it.
      double nd2 = kInf;
      const int nn = BruteNearest(pts, dim, q.data(), ex, kInf, &nd2);
      std::vector<double> bounds = {kInf, ur(rng), 0.0};
      if (nn >= 0) {
        bounds.push_back(nd2);
        bounds.push_back(std::nextafter(nd2, kInf));
        bounds.push_back(2.0 * nd2 + 1e-3);
      }
      for (const double b2 : bounds) {
        INFO("bound2 = " << b2 << ", exclude = " << ex);
        double want_d2 = -1.0, got_d2 = -1.0;
        const int want = BruteNearest(pts, dim, q.data(), ex, b2, &want_d2);
        const int got = tree.Nearest(q.data(), ex, b2, &got_d2);
        REQUIRE(got == want);
        if (want >= 0) REQUIRE(got_d2 == want_d2);
      }
    }
  }
}

}  // namespace

TEST_CASE("KdTree radius and nearest queries equal brute force", "[culling][kdtree]") {
  std::mt19937_64 rng(20240611);
  for (const int dim : {2, 3}) {
    for (const Layout layout :
         {Layout::kUniform, Layout::kLattice, Layout::kCollinear, Layout::kClustered}) {
      for (const int num : {0, 1, 7, 8, 9, KdTree::kLeafSize - 1, KdTree::kLeafSize,
                            KdTree::kLeafSize + 1, 2 * KdTree::kLeafSize + 1, 1000}) {
        INFO("dim " << dim << ", " << Name(layout) << ", " << num << " points");
        const std::vector<double> pts = MakePoints(rng, num, dim, layout);
        KdTree tree;
        tree.Build(pts.data(), num, dim);
        CheckStructure(tree, pts, dim);
        CheckQueries(tree, pts, dim, rng);
      }
    }
  }
}

TEST_CASE("KdTree Nearest breaks ties by the smallest id", "[culling][kdtree]") {
  // 40 copies of the same two points, ids interleaved: every query at a
  // lattice point sees many exact ties.
  for (const int dim : {2, 3}) {
    std::vector<double> pts;
    for (int i = 0; i < 80; ++i) {
      for (int a = 0; a < dim; ++a) pts.push_back(i % 2 == 0 ? 1.0 : -1.0);
    }
    KdTree tree;
    tree.Build(pts.data(), 80, dim);
    const std::vector<double> origin(dim, 0.0), plus(dim, 1.0), minus(dim, -1.0);
    double d2 = 0.0;
    CHECK(tree.Nearest(origin.data(), -1, kInf, &d2) == 0);  // both at the same distance
    CHECK(tree.Nearest(origin.data(), 0, kInf, &d2) == 1);
    CHECK(tree.Nearest(plus.data(), -1, kInf, &d2) == 0);
    CHECK(d2 == 0.0);
    CHECK(tree.Nearest(plus.data(), 0, kInf, &d2) == 2);
    CHECK(tree.Nearest(minus.data(), -1, kInf, &d2) == 1);
    CHECK(tree.Nearest(minus.data(), 1, kInf, &d2) == 3);
    // The bound is strict: nothing is strictly closer than the nearest distance.
    CHECK(tree.Nearest(origin.data(), -1, static_cast<double>(dim), &d2) == -1);
    CHECK(tree.Nearest(origin.data(), -1, std::nextafter(static_cast<double>(dim), kInf), &d2) ==
          0);
  }
}

TEST_CASE("KdTree rebuilt on a smaller or equal set reuses its storage", "[culling][kdtree]") {
  std::mt19937_64 rng(99);
  for (const int dim : {2, 3}) {
    const std::vector<double> big = MakePoints(rng, 1000, dim, Layout::kClustered);
    std::vector<std::vector<double>> sets;
    for (const int num : {1000, 999, 640, 576, 300, 37, 9, 8, 1, 0}) {
      sets.push_back(MakePoints(rng, num, dim, Layout::kUniform));
    }
    KdTree tree;
    tree.Build(big.data(), 1000, dim);
    long count = 0;
    {
      safeqp_test::ScopedAllocationCount counter;
      for (const std::vector<double>& s : sets) {
        tree.Build(s.data(), static_cast<int>(s.size()) / dim, dim);
      }
      count = counter.count();
    }
    INFO("dim " << dim);
    CHECK(count == 0);
    // The last rebuilds leave no stale state behind.
    for (const std::vector<double>& s : sets) {
      const int num = static_cast<int>(s.size()) / dim;
      tree.Build(s.data(), num, dim);
      CheckStructure(tree, s, dim);
      CheckQueries(tree, s, dim, rng);
    }
  }
}

TEST_CASE("KdTree Search visits every point once when Visit always returns true",
          "[culling][kdtree]") {
  struct All {
    std::vector<int> slots;
    int nodes = 0;
    bool Visit(const KdTree::Node&) {
      ++nodes;
      return true;
    }
    void Point(int slot) { slots.push_back(slot); }
  };
  struct None {
    int points = 0;
    bool Visit(const KdTree::Node&) { return false; }
    void Point(int) { ++points; }
  };
  std::mt19937_64 rng(5);
  for (const int dim : {2, 3}) {
    for (const int num : {0, 1, 8, 9, KdTree::kLeafSize, KdTree::kLeafSize + 1, 100, 1000}) {
      INFO("dim " << dim << ", " << num << " points");
      const std::vector<double> pts = MakePoints(rng, num, dim, Layout::kUniform);
      KdTree tree;
      tree.Build(pts.data(), num, dim);
      const std::vector<double> q(dim, 0.3);
      All all;
      tree.Search(q.data(), all);
      std::sort(all.slots.begin(), all.slots.end());
      std::vector<int> want(num);
      for (int s = 0; s < num; ++s) want[s] = s;
      CHECK(all.slots == want);
      // Each node once: a binary tree with L leaves has 2L - 1 nodes.
      int leaves = 0;
      if (num > 0) {
        std::vector<int> stack = {0};
        while (!stack.empty()) {
          const KdTree::Node& nd = tree.node(stack.back());
          stack.pop_back();
          if (nd.left < 0) {
            ++leaves;
          } else {
            stack.push_back(nd.left);
            stack.push_back(nd.right);
          }
        }
      }
      CHECK(all.nodes == (num == 0 ? 0 : 2 * leaves - 1));
      None none;
      tree.Search(q.data(), none);
      CHECK(none.points == 0);
    }
  }
}

TEST_CASE("KdTree SearchOpen answers each query as a brute-force scan does", "[culling][kdtree]") {
  // Query k: the points with |x - c_k|^2 <= r_k^2 (a ball per query). A node
  // keeps the queries whose ball meets its box; a point reports each open
  // query it satisfies. Expected: a scan of every point for every query.
  struct Balls {
    const KdTree& tree;
    const std::vector<double>& centres;  // queries x dim
    const std::vector<double>& r2;
    int dim;
    std::vector<std::vector<int>> found;  // per query: ids
    long tests = 0;
    int Visit(const KdTree::Node& nd, const int* open, int n_open, int* still) {
      int count = 0;
      for (int q = 0; q < n_open; ++q) {
        ++tests;
        if (tree.BoxDistance2(nd, &centres[open[q] * dim]) <= r2[open[q]]) still[count++] = open[q];
      }
      return count;
    }
    void Point(int slot, const int* open, int n_open) {
      const double* x = tree.Point(slot);
      for (int q = 0; q < n_open; ++q) {
        const double* c = &centres[open[q] * dim];
        double d2 = 0.0;
        for (int a = 0; a < dim; ++a) d2 += (x[a] - c[a]) * (x[a] - c[a]);
        if (d2 <= r2[open[q]]) found[open[q]].push_back(tree.Id(slot));
      }
    }
  };
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.2, 1.2), rad(0.0, 0.5);
  for (const int dim : {2, 3}) {
    for (const Layout layout : {Layout::kUniform, Layout::kClustered, Layout::kLattice}) {
      for (const int num : {0, 1, KdTree::kLeafSize + 1, 300, 2000}) {
        INFO("dim " << dim << ", " << Name(layout) << ", " << num << " points");
        const std::vector<double> pts = MakePoints(rng, num, dim, layout);
        KdTree tree;
        tree.Build(pts.data(), num, dim);
        const int queries = 23;
        std::vector<double> centres(queries * dim), r2(queries);
        for (double& c : centres) c = u(rng);
        for (double& r : r2) r = rad(rng) * rad(rng);
        // A subset of the queries, in a scrambled order, is searched.
        std::vector<int> first;
        for (int k = queries - 1; k >= 0; k -= 2) first.push_back(k);
        std::vector<int> pool(tree.PoolSize(static_cast<int>(first.size())));
        std::copy(first.begin(), first.end(), pool.begin());
        Balls v{tree, centres, r2, dim, std::vector<std::vector<int>>(queries)};
        tree.SearchOpen(centres.data(), v, pool.data(), static_cast<int>(first.size()));
        long brute_tests = 0;
        for (int k = 0; k < queries; ++k) {
          std::vector<int> want;
          const bool searched = std::find(first.begin(), first.end(), k) != first.end();
          for (int id = 0; id < num && searched; ++id) {
            double d2 = 0.0;
            for (int a = 0; a < dim; ++a) {
              d2 += (pts[id * dim + a] - centres[k * dim + a]) *
                    (pts[id * dim + a] - centres[k * dim + a]);
            }
            if (d2 <= r2[k]) want.push_back(id);
            ++brute_tests;
          }
          std::vector<int> got = v.found[k];
          std::sort(got.begin(), got.end());
          CAPTURE(k);
          CHECK(got == want);
        }
        // Pruning per query: far fewer node tests than a scan of every point.
        if (num >= 2000) CHECK(v.tests < brute_tests / 4);
      }
    }
  }
}

TEST_CASE("KdTree box distances bound every point of the box", "[culling][kdtree]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  for (const int dim : {2, 3}) {
    const std::vector<double> pts = MakePoints(rng, 500, dim, Layout::kClustered);
    KdTree tree;
    tree.Build(pts.data(), 500, dim);
    for (int t = 0; t < 50; ++t) {
      std::vector<double> q(dim);
      for (double& c : q) c = u(rng);
      std::vector<int> stack = {0};
      while (!stack.empty()) {
        const KdTree::Node& nd = tree.node(stack.back());
        stack.pop_back();
        // Reference: distance to the clamped point / the farthest corner.
        double near2 = 0.0, far2 = 0.0;
        for (int a = 0; a < dim; ++a) {
          const double c = std::min(std::max(q[a], nd.lo[a]), nd.hi[a]);
          near2 += (c - q[a]) * (c - q[a]);
          const double f = std::max(std::fabs(q[a] - nd.lo[a]), std::fabs(nd.hi[a] - q[a]));
          far2 += f * f;
        }
        CHECK(tree.BoxDistance2(nd, q.data()) == Approx(near2).margin(1e-12));
        CHECK(tree.BoxFarDistance2(nd, q.data()) == Approx(far2).margin(1e-12));
        for (int s = nd.begin; s < nd.end; ++s) {
          const double d2 = Dist2(tree.Point(s), q.data(), dim);
          REQUIRE(tree.BoxDistance2(nd, q.data()) <= d2);
          REQUIRE(tree.BoxFarDistance2(nd, q.data()) >= d2);
        }
        if (nd.left >= 0) {
          stack.push_back(nd.left);
          stack.push_back(nd.right);
        }
      }
    }
  }
}

TEST_CASE("KdTree is deterministic: the same points give the same tree", "[culling][kdtree]") {
  std::mt19937_64 rng(3);
  for (const Layout layout : {Layout::kLattice, Layout::kUniform}) {
    const std::vector<double> pts = MakePoints(rng, 777, 2, layout);
    KdTree a, b;
    a.Build(pts.data(), 777, 2);
    const std::vector<double> other = MakePoints(rng, 900, 2, Layout::kUniform);
    b.Build(other.data(), 900, 2);  // different history
    b.Build(pts.data(), 777, 2);
    for (int s = 0; s < 777; ++s) REQUIRE(a.Id(s) == b.Id(s));
    std::vector<int> stack = {0};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const KdTree::Node &na = a.node(k), &nb = b.node(k);
      REQUIRE(na.begin == nb.begin);
      REQUIRE(na.end == nb.end);
      REQUIRE(na.left == nb.left);
      REQUIRE(na.right == nb.right);
      if (na.left >= 0) {
        stack.push_back(na.left);
        stack.push_back(na.right);
      }
    }
  }
}

namespace {

// Node-for-node equality of two trees over the same slots, depth-first from
// the root; returns the number of nodes compared.
int RequireSameNodes(const KdTree& a, const KdTree& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.height() == b.height());
  for (int s = 0; s < a.size(); ++s) REQUIRE(a.Id(s) == b.Id(s));
  if (a.empty()) return 0;
  std::vector<int> stack = {0};
  int visited = 0;
  while (!stack.empty()) {
    const int k = stack.back();
    stack.pop_back();
    ++visited;
    const KdTree::Node &x = a.node(k), &y = b.node(k);
    REQUIRE(x.begin == y.begin);
    REQUIRE(x.end == y.end);
    REQUIRE(x.left == y.left);
    REQUIRE(x.right == y.right);
    REQUIRE(x.rad == y.rad);
    for (int q = 0; q < 3; ++q) {
      REQUIRE(x.lo[q] == y.lo[q]);
      REQUIRE(x.hi[q] == y.hi[q]);
      REQUIRE(x.c[q] == y.c[q]);
    }
    for (int q = 0; q < 2; ++q) {
      REQUIRE(x.e[q] == y.e[q]);
      REQUIRE(x.olo[q] == y.olo[q]);
      REQUIRE(x.ohi[q] == y.ohi[q]);
    }
    if (x.left >= 0) {
      stack.push_back(x.right);
      stack.push_back(x.left);
    }
  }
  return visited;
}

}  // namespace

TEST_CASE("KdTree built with a thread pool is the serial tree node for node", "[culling][kdtree]") {
  std::mt19937_64 rng(17);
  for (const int dim : {2, 3}) {
    for (const int num : {KdTree::kParallelBuild - 1, KdTree::kParallelBuild, 1000, 4099}) {
      for (const Layout layout : {Layout::kLattice, Layout::kUniform}) {
        const std::vector<double> pts = MakePoints(rng, num, dim, layout);
        KdTree serial;
        serial.Build(pts.data(), num, dim);
        for (const int threads : {2, 3}) {
          INFO("dim " << dim << ", " << num << " points, " << threads << " threads");
          safeqp::ThreadPool pool(threads);
          KdTree par;
          par.Build(pts.data(), num, dim, &pool);
          {
            safeqp_test::ScopedAllocationCount counter;
            par.Build(pts.data(), num, dim, &pool);  // again: reused storage
            CHECK(counter.count() == 0);
          }
          // Depth-first from the root: the same nodes at the same indices.
          CHECK(RequireSameNodes(serial, par) >= 2 * (num / KdTree::kLeafSize) - 1);
        }
      }
    }
  }
}

TEST_CASE("KdTree SlotOf inverts Id, and Refit keeps the slots", "[culling][kdtree]") {
  // The culling's search asks whether a node holds a point by its slot.
  std::mt19937_64 rng(23);
  for (const int dim : {2, 3}) {
    for (const int num : {1, 9, 1000}) {
      INFO("dim " << dim << ", " << num << " points");
      std::vector<double> pts = MakePoints(rng, num, dim, Layout::kUniform);
      safeqp::ThreadPool pool(2);
      KdTree tree;
      tree.Build(pts.data(), num, dim, &pool);
      for (int round = 0; round < 2; ++round) {
        std::vector<int> seen(num, 0);
        for (int id = 0; id < num; ++id) {
          const int slot = tree.SlotOf(id);
          REQUIRE(slot >= 0);
          REQUIRE(slot < num);
          REQUIRE(tree.Id(slot) == id);
          ++seen[slot];
          // The slot's point is the point itself.
          for (int a = 0; a < dim; ++a) REQUIRE(tree.Point(slot)[a] == pts[id * dim + a]);
        }
        for (int slot = 0; slot < num; ++slot) REQUIRE(seen[slot] == 1);
        for (double& x : pts) x += 0.5;
        tree.Refit(pts.data(), &pool);
      }
    }
  }
}

TEST_CASE("KdTree refitted to the same points is its Build node for node", "[culling][kdtree]") {
  std::mt19937_64 rng(29);
  for (const int dim : {2, 3}) {
    for (const Layout layout : {Layout::kUniform, Layout::kLattice, Layout::kClustered}) {
      for (const int num : {1, 9, 1000}) {
        INFO("dim " << dim << ", " << Name(layout) << ", " << num << " points");
        const std::vector<double> pts = MakePoints(rng, num, dim, layout);
        KdTree built, refitted;
        built.Build(pts.data(), num, dim);
        refitted.Build(pts.data(), num, dim);
        refitted.Refit(pts.data());
        RequireSameNodes(built, refitted);
      }
    }
  }
}

TEST_CASE("KdTree refitted to moved points answers every query as brute force does",
          "[culling][kdtree]") {
  // The points move by small steps (the engine's case), by jumps to other
  // layouts (the partition no longer matches: only pruning suffers) and onto
  // one point; after each Refit the boxes are tight, the balls and oriented
  // boxes hold every point, and radius and nearest queries equal brute force.
  std::mt19937_64 rng(31);
  std::normal_distribution<double> step(0.0, 0.05);
  for (const int dim : {2, 3}) {
    for (const int num : {1, 8, 9, 17, 600}) {
      std::vector<double> pts = MakePoints(rng, num, dim, Layout::kUniform);
      KdTree tree;
      tree.Build(pts.data(), num, dim);
      for (int round = 0; round < 6; ++round) {
        INFO("dim " << dim << ", " << num << " points, round " << round);
        if (round < 3) {
          for (double& x : pts) x += step(rng);
        } else if (round == 3) {
          pts = MakePoints(rng, num, dim, Layout::kCollinear);
        } else if (round == 4) {
          pts = MakePoints(rng, num, dim, Layout::kClustered);
        } else {
          std::fill(pts.begin(), pts.end(), 1.25);
        }
        tree.Refit(pts.data());
        CheckStructure(tree, pts, dim);
        CheckQueries(tree, pts, dim, rng);
      }
    }
  }
}

TEST_CASE("KdTree Refit on a thread pool is the serial refit node for node, and allocates nothing",
          "[culling][kdtree]") {
  std::mt19937_64 rng(37);
  std::normal_distribution<double> step(0.0, 0.3);
  for (const int dim : {2, 3}) {
    for (const int num : {KdTree::kParallelBuild - 1, KdTree::kParallelBuild, 4099}) {
      const std::vector<double> before = MakePoints(rng, num, dim, Layout::kUniform);
      std::vector<double> after = before;
      for (double& x : after) x += step(rng);
      KdTree serial;
      serial.Build(before.data(), num, dim);
      serial.Refit(after.data());
      for (const int threads : {2, 3}) {
        INFO("dim " << dim << ", " << num << " points, " << threads << " threads");
        safeqp::ThreadPool pool(threads);
        KdTree par;
        par.Build(before.data(), num, dim, &pool);
        {
          safeqp_test::ScopedAllocationCount counter;
          par.Refit(after.data(), &pool);
          CHECK(counter.count() == 0);
        }
        RequireSameNodes(serial, par);
      }
    }
  }
}
