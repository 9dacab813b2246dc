#include "safeqp/core/spatial_index.h"

#include <algorithm>
#include <cassert>
#include <limits>

namespace safeqp {

void KdTree::Build(const double* points, int num, int dim) {
  assert(dim == 2 || dim == 3);
  dim_ = dim;
  num_ = num;
  src_ = points;
  ids_.resize(num);
  for (int i = 0; i < num; ++i) ids_[i] = i;
  nodes_.clear();  // keeps capacity
  height_ = 0;
  if (num > 0) {
    nodes_.reserve(4 * (num / kLeafSize + 1) + 1);  // a leaf holds >= kLeafSize / 2 points
    BuildNode(0, num, 1);
  }
  pts_.resize(static_cast<size_t>(num) * dim);
  for (int s = 0; s < num; ++s) {
    for (int a = 0; a < dim; ++a)
      pts_[static_cast<size_t>(s) * dim + a] = points[ids_[s] * dim + a];
  }
  src_ = nullptr;
}

int KdTree::BuildNode(int begin, int end, int depth) {
  const int n = dim_;
  height_ = std::max(height_, depth);
  const int k = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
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
  if (end - begin > kLeafSize) {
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
    nd.left = BuildNode(begin, mid, depth + 1);
    nd.right = BuildNode(mid, end, depth + 1);
  }
  nodes_[k] = nd;
  return k;
}

double KdTree::BoxDistance2(const Node& nd, const double* q) const {
  double d2 = 0.0;
  for (int a = 0; a < dim_; ++a) {
    const double e = q[a] < nd.lo[a] ? nd.lo[a] - q[a] : (q[a] > nd.hi[a] ? q[a] - nd.hi[a] : 0.0);
    d2 += e * e;
  }
  return d2;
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
