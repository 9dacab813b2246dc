#include "safeqp/core/spatial_index.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "safeqp/core/thread_pool.h"

namespace safeqp {

namespace {

// Widens an oriented box's extents [lo0, hi0] x [lo1, hi1] by far more than
// the rounding of the projections (relative to the extent, as every quantity
// there is a difference from the node's centre).
void Widen(double* lo0, double* hi0, double* lo1, double* hi1) {
  const double ext = std::max(std::max(*hi0 - *lo0, *hi1 - *lo1), 0.0);
  const double pad = 1e-12 * ext + 1e-300;
  *lo0 -= pad;
  *lo1 -= pad;
  *hi0 += pad;
  *hi1 += pad;
}

// Rounded up by far more than the few rounding errors of |x - c|.
double BallRadius(double r2) { return std::sqrt(r2) * (1.0 + 1e-12) + 1e-300; }

// The node's box lo/hi as its oriented box (axes (1, 0), (0, 1)); lo - c and
// hi - c are rounded, so widened like Widen. 3-D nodes carry none (zeros).
void AxisBox(int n, KdTree::Node* nd) {
  nd->e[0] = 1.0;
  nd->e[1] = 0.0;
  const double ext = n == 2 ? std::max(nd->hi[0] - nd->lo[0], nd->hi[1] - nd->lo[1]) : 0.0;
  const double pad = 1e-12 * ext + 1e-300;
  for (int a = 0; a < 2; ++a) {
    nd->olo[a] = n == 2 ? nd->lo[a] - nd->c[a] - pad : 0.0;
    nd->ohi[a] = n == 2 ? nd->hi[a] - nd->c[a] + pad : 0.0;
  }
}

}  // namespace

void KdTree::Build(const double* points, int num, int dim, ThreadPool* pool) {
  assert(dim == 2 || dim == 3);
  dim_ = dim;
  num_ = num;
  src_ = points;
  ids_.resize(num);
  for (int i = 0; i < num; ++i) ids_[i] = i;
  nodes_.clear();  // keeps capacity
  height_ = 0;
  if (num > 0) {
    const size_t capacity = 4 * (num / kLeafSize + 1) + 1;  // a leaf holds >= kLeafSize / 2 points
    nodes_.reserve(capacity);
    if (pool != nullptr && pool->threads() >= 2 && num >= kParallelBuild) {
      // The root, then its subtrees on two threads: the left one into nodes_
      // after the root, the right one into right_, appended after it. Serial
      // BuildNode numbers the nodes the same way (root, left subtree, right
      // subtree, each depth-first), so the tree is the same.
      Node root = MakeNode(0, num);
      struct Halves {
        int mid, num;
        int heights[2];
      } job{Split(root, 0, num), num, {1, 1}};
      nodes_.push_back(root);
      right_.clear();
      right_.reserve(capacity);
      // Two pointers captured: std::function keeps them without allocating.
      pool->ParallelFor(2, [this, &job](int begin, int end, int) {
        for (int side = begin; side < end; ++side) {
          if (side == 0) {
            BuildNode(0, job.mid, 2, &nodes_, &job.heights[0]);
          } else {
            BuildNode(job.mid, job.num, 2, &right_, &job.heights[1]);
          }
        }
      });
      const int* heights = job.heights;
      const int offset = static_cast<int>(nodes_.size());
      for (Node nd : right_) {
        if (nd.left >= 0) {
          nd.left += offset;
          nd.right += offset;
        }
        nodes_.push_back(nd);
      }
      nodes_[0].left = 1;
      nodes_[0].right = offset;
      height_ = std::max(heights[0], heights[1]);
    } else {
      BuildNode(0, num, 1, &nodes_, &height_);
    }
  }
  pts_.resize(static_cast<size_t>(num) * dim);
  slots_.resize(num);
  for (int s = 0; s < num; ++s) {
    for (int a = 0; a < dim; ++a)
      pts_[static_cast<size_t>(s) * dim + a] = points[ids_[s] * dim + a];
    slots_[ids_[s]] = s;
  }
  src_ = nullptr;
}

KdTree::Node KdTree::MakeNode(int begin, int end) const {
  const int n = dim_;
  Node nd;
  nd.begin = begin;
  nd.end = end;
  nd.left = nd.right = -1;
  for (int a = 0; a < 3; ++a) {
    nd.lo[a] = std::numeric_limits<double>::infinity();
    nd.hi[a] = -std::numeric_limits<double>::infinity();
  }
  for (int s = begin; s < end; ++s) {
    const double* x = src_ + ids_[s] * n;
    for (int a = 0; a < n; ++a) {
      nd.lo[a] = std::min(nd.lo[a], x[a]);
      nd.hi[a] = std::max(nd.hi[a], x[a]);
    }
  }
  double r2 = 0.0;
  for (int a = 0; a < 3; ++a) nd.c[a] = a < n ? 0.5 * (nd.lo[a] + nd.hi[a]) : 0.0;
  for (int s = begin; s < end; ++s) {
    const double* x = src_ + ids_[s] * n;
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) d2 += (x[a] - nd.c[a]) * (x[a] - nd.c[a]);
    r2 = std::max(r2, d2);
  }
  nd.rad = BallRadius(r2);
  AxisBox(n, &nd);
  if (n == 2 && end - begin >= 2) OrientBox(begin, end, &nd);
  return nd;
}

int KdTree::Split(const Node& nd, int begin, int end) {
  const int n = dim_;
  int axis = 0;
  for (int a = 1; a < n; ++a) {
    if (nd.hi[a] - nd.lo[a] > nd.hi[axis] - nd.lo[axis]) axis = a;
  }
  const int mid = begin + (end - begin) / 2;
  const double* src = src_;
  // (coordinate, id) order: a strict total order, so the split is the same
  // whatever the library's nth_element does with ties.
  std::nth_element(ids_.begin() + begin, ids_.begin() + mid, ids_.begin() + end,
                   [src, n, axis](int i, int j) {
                     const double xi = src[i * n + axis], xj = src[j * n + axis];
                     return xi < xj || (xi == xj && i < j);
                   });
  return mid;
}

int KdTree::BuildNode(int begin, int end, int depth, std::vector<Node>* out, int* height) {
  *height = std::max(*height, depth);
  const int k = static_cast<int>(out->size());
  out->push_back(Node{});
  Node nd = MakeNode(begin, end);
  if (end - begin > kLeafSize) {
    const int mid = Split(nd, begin, end);
    nd.left = BuildNode(begin, mid, depth + 1, out, height);
    nd.right = BuildNode(mid, end, depth + 1, out, height);
  }
  (*out)[k] = nd;
  return k;
}

void KdTree::OrientBox(int begin, int end, Node* nd) const {
  // Principal axis of the points (about the box centre: the covariance's
  // eigenvector does not depend on the origin, the sums stay small).
  double mx = 0.0, my = 0.0;
  const double cnt = end - begin;
  for (int s = begin; s < end; ++s) {
    const double* x = src_ + ids_[s] * 2;
    mx += x[0] - nd->c[0];
    my += x[1] - nd->c[1];
  }
  mx /= cnt;
  my /= cnt;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (int s = begin; s < end; ++s) {
    const double* x = src_ + ids_[s] * 2;
    const double dx = x[0] - nd->c[0] - mx, dy = x[1] - nd->c[1] - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  const double e0 = std::cos(angle), e1 = std::sin(angle);
  double lo0 = std::numeric_limits<double>::infinity(), hi0 = -lo0, lo1 = lo0, hi1 = -lo0;
  for (int s = begin; s < end; ++s) {
    const double* x = src_ + ids_[s] * 2;
    const double dx = x[0] - nd->c[0], dy = x[1] - nd->c[1];
    const double u = dx * e0 + dy * e1, v = -dx * e1 + dy * e0;
    lo0 = std::min(lo0, u);
    hi0 = std::max(hi0, u);
    lo1 = std::min(lo1, v);
    hi1 = std::max(hi1, v);
  }
  Widen(&lo0, &hi0, &lo1, &hi1);
  const double area = (hi0 - lo0) * (hi1 - lo1);
  const double box = (nd->hi[0] - nd->lo[0]) * (nd->hi[1] - nd->lo[1]);
  if (!(area < box)) return;  // keep lo/hi
  nd->e[0] = e0;
  nd->e[1] = e1;
  nd->olo[0] = lo0;
  nd->olo[1] = lo1;
  nd->ohi[0] = hi0;
  nd->ohi[1] = hi1;
}

void KdTree::Refit(const double* points, ThreadPool* pool) {
  const int count = static_cast<int>(nodes_.size());
  if (count == 0) {
    GatherSlots(points, 0, num_);
    return;
  }
  const Node& root = nodes_[0];
  if (pool != nullptr && pool->threads() >= 2 && num_ >= kParallelBuild && root.left >= 0) {
    // The root's subtrees are the node ranges [1, right) and [right, count),
    // holding the slots [0, mid) and [mid, num_). (One reference captured:
    // the closure fits std::function's buffer, so nothing is allocated.)
    struct {
      const double* points;
      int split, count, mid;
    } a{points, root.right, count, nodes_[root.right].begin};
    pool->ParallelFor(2, [this, &a](int begin, int end, int) {
      for (int side = begin; side < end; ++side) {
        if (side == 0) {
          GatherSlots(a.points, 0, a.mid);
          RefitNodes(1, a.split);
        } else {
          GatherSlots(a.points, a.mid, num_);
          RefitNodes(a.split, a.count);
        }
      }
    });
    RefitNodes(0, 1);
  } else {
    GatherSlots(points, 0, num_);
    RefitNodes(0, count);
  }
}

void KdTree::GatherSlots(const double* points, int first, int last) {
  const int n = dim_;
  for (int s = first; s < last; ++s) {
    for (int a = 0; a < n; ++a) pts_[static_cast<size_t>(s) * n + a] = points[ids_[s] * n + a];
  }
}

void KdTree::RefitNodes(int first, int last) {
  // The dimension as a constant where it is one (the loops over points then
  // unroll); the same operations in the same order either way.
  if (dim_ == 2) {
    RefitNodesOf<2>(first, last);
  } else if (dim_ == 3) {
    RefitNodesOf<3>(first, last);
  } else {
    RefitNodesOf<0>(first, last);
  }
}

template <int N>
void KdTree::RefitNodesOf(int first, int last) {
  const int n = N > 0 ? N : dim_;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int k = last - 1; k >= first; --k) {  // children are numbered after their parent
    Node& nd = nodes_[k];
    const double* x0 = pts_.data() + static_cast<size_t>(nd.begin) * n;
    const double* x1 = pts_.data() + static_cast<size_t>(nd.end) * n;
    if (nd.left < 0) {
      for (int a = 0; a < n; ++a) {
        nd.lo[a] = kInf;
        nd.hi[a] = -kInf;
      }
      for (const double* x = x0; x < x1; x += n) {
        for (int a = 0; a < n; ++a) {
          nd.lo[a] = std::min(nd.lo[a], x[a]);
          nd.hi[a] = std::max(nd.hi[a], x[a]);
        }
      }
    } else {  // the union of the children's tight boxes is the tight box
      const Node& l = nodes_[nd.left];
      const Node& r = nodes_[nd.right];
      for (int a = 0; a < n; ++a) {
        nd.lo[a] = std::min(l.lo[a], r.lo[a]);
        nd.hi[a] = std::max(l.hi[a], r.hi[a]);
      }
    }
    for (int a = 0; a < n; ++a) nd.c[a] = 0.5 * (nd.lo[a] + nd.hi[a]);
    // Ball and oriented box from the points, as MakeNode and OrientBox make them.
    const bool oriented = n == 2 && !(nd.e[0] == 1.0 && nd.e[1] == 0.0);
    const double e0 = nd.e[0], e1 = nd.e[1];
    double r2 = 0.0;
    double lo0 = kInf, hi0 = -kInf, lo1 = kInf, hi1 = -kInf;
    for (const double* x = x0; x < x1; x += n) {
      double d2 = 0.0;
      for (int a = 0; a < n; ++a) d2 += (x[a] - nd.c[a]) * (x[a] - nd.c[a]);
      r2 = std::max(r2, d2);
      if (oriented) {
        const double dx = x[0] - nd.c[0], dy = x[1] - nd.c[1];
        const double u = dx * e0 + dy * e1, v = -dx * e1 + dy * e0;
        lo0 = std::min(lo0, u);
        hi0 = std::max(hi0, u);
        lo1 = std::min(lo1, v);
        hi1 = std::max(hi1, v);
      }
    }
    nd.rad = BallRadius(r2);
    if (n != 2) continue;
    if (oriented) {
      Widen(&lo0, &hi0, &lo1, &hi1);
      if ((hi0 - lo0) * (hi1 - lo1) < (nd.hi[0] - nd.lo[0]) * (nd.hi[1] - nd.lo[1])) {
        nd.olo[0] = lo0;
        nd.olo[1] = lo1;
        nd.ohi[0] = hi0;
        nd.ohi[1] = hi1;
        continue;
      }
    }
    AxisBox(n, &nd);  // axis-aligned, or the box lo/hi is now the smaller
  }
}

double KdTree::BoxFarDistance2(const Node& nd, const double* q) const {
  double d2 = 0.0;
  for (int a = 0; a < dim_; ++a) {
    const double e = std::max(q[a] - nd.lo[a], nd.hi[a] - q[a]);
    d2 += e * e;
  }
  return d2;
}

namespace {

struct RadiusVisitor {
  const KdTree& tree;
  const double* q;
  double r2;
  int exclude;
  std::vector<int>* out;
  bool Visit(const KdTree::Node& nd) const { return tree.BoxDistance2(nd, q) <= r2; }
  void Point(int slot) const {
    const double* x = tree.Point(slot);
    double d2 = 0.0;
    for (int a = 0; a < tree.dim(); ++a) d2 += (x[a] - q[a]) * (x[a] - q[a]);
    const int id = tree.Id(slot);
    if (d2 <= r2 && id != exclude) out->push_back(id);
  }
};

struct NearestVisitor {
  const KdTree& tree;
  const double* q;
  int exclude;
  double best2;
  int best = -1;
  bool Visit(const KdTree::Node& nd) const { return tree.BoxDistance2(nd, q) <= best2; }
  void Point(int slot) {
    const int id = tree.Id(slot);
    if (id == exclude) return;
    const double* x = tree.Point(slot);
    double d2 = 0.0;
    for (int a = 0; a < tree.dim(); ++a) d2 += (x[a] - q[a]) * (x[a] - q[a]);
    if (d2 < best2 || (d2 == best2 && best >= 0 && id < best)) {
      best2 = d2;
      best = id;
    }
  }
};

}  // namespace

void KdTree::RadiusQuery(const double* q, double r2, int exclude, std::vector<int>* out) const {
  const size_t first = out->size();
  RadiusVisitor v{*this, q, r2, exclude, out};
  Search(q, v);
  std::sort(out->begin() + static_cast<std::ptrdiff_t>(first), out->end());
}

int KdTree::Nearest(const double* q, int exclude, double bound2, double* d2) const {
  NearestVisitor v{*this, q, exclude, bound2};
  Search(q, v);
  if (v.best >= 0) *d2 = v.best2;
  return v.best;
}

}  // namespace safeqp
