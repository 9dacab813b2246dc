// A static k-d tree over one snapshot of points (agents and obstacles), rebuilt
// every step, for the exact neighbour queries of the many-agent engine.
//
// Why a tree of our own and not nanoflann: the exact culling of
// core/neighbor_culling.h is a branch-and-bound over node boxes with bounds
// that are not distances (upper bounds of a QP row's value or of the RPRF
// reshaping term phi_kj over a box). nanoflann exposes radius and k-nearest
// searches with distance metrics only; its node layout is internal. A uniform
// cell grid would answer radius queries but not the branch-and-bound, and its
// size depends on how far the agents spread. The tree here is ~150 lines,
// deterministic (same points, same tree, same answers), and allocation-free
// after the first Build of a given size.
//
// Layout: points are copied in tree order (`Point(slot)`), `Id(slot)` is the
// caller's index. Each node holds the tight bounding box of its points, the
// slot range [begin, end) and its two children (-1 for a leaf), and for the
// culling's bounds a ball around the box centre and (2-D) an oriented box
// along the points' principal axes. Splits are at the median of the widest
// box side; leaves hold at most kLeafSize points.
//
// Between Builds the engine may Refit the tree to the points' new positions
// (same partition, boxes recomputed): exact as ever, cheaper than a Build.
//
// Thread safety: Build and Refit mutate; every query is const and may run from many
// threads at once.
#ifndef SAFEQP_CORE_SPATIAL_INDEX_H_
#define SAFEQP_CORE_SPATIAL_INDEX_H_

#include <cstddef>
#include <vector>

namespace safeqp {

class ThreadPool;

/// k-d tree over points of dimension 2 or 3 (see file comment).
class KdTree {
 public:
  static constexpr int kLeafSize = 8;

  struct Node {
    double lo[3], hi[3];  ///< Tight bounding box (first dim entries used).
    double c[3];          ///< Centre of the box.
    double rad;           ///< Bounds |x - c| over the node's points (rounded up).
    /// 2-D only: an oriented box holding the points. Axes e = (e0, e1) and
    /// (-e1, e0); each point x has (x - c).e in [olo[0], ohi[0]] and
    /// (x - c).(-e1, e0) in [olo[1], ohi[1]] (widened past rounding). The
    /// principal axes of the points when that box is smaller than lo/hi,
    /// else e = (1, 0) and the box lo/hi itself.
    double e[2], olo[2], ohi[2];
    int begin, end;   ///< Slot range of the node's points.
    int left, right;  ///< Children; -1 for a leaf.
  };

  /// Builds the tree over `num` points (num x dim, row-major), dim in {2, 3}.
  /// O(num log num); reuses its storage (no allocation when num does not grow).
  /// With a pool of two or more threads the root's two subtrees are built at
  /// once (from kParallelBuild points); the tree is the same node for node.
  void Build(const double* points, int num, int dim, ThreadPool* pool = nullptr);
  /// Fewest points for which Build uses its pool.
  static constexpr int kParallelBuild = 512;

  /// The tree of the last Build over the same points moved to `points` (same
  /// num and dim): the same nodes, slots and splits, each node's boxes and
  /// ball recomputed from its points (tight, as Build makes them), the
  /// oriented box along its axes from the Build (or the box lo/hi, when that
  /// is now the smaller). Every query answers as exactly as after a Build;
  /// only pruning, and so the cost, degrades as the points move away from
  /// the partition they were split by. O(num log num) without the sorting
  /// and principal axes of a Build; allocates nothing. Requires a Build of
  /// `num` points before.
  void Refit(const double* points, ThreadPool* pool = nullptr);

  int dim() const { return dim_; }
  int size() const { return num_; }
  bool empty() const { return num_ == 0; }
  const Node& node(int k) const { return nodes_[k]; }
  const double* Point(int slot) const { return &pts_[static_cast<std::size_t>(slot) * dim_]; }
  int Id(int slot) const { return ids_[slot]; }
  /// The slot of point `id` (Id(SlotOf(id)) == id); a node holds the point
  /// when its [begin, end) holds the slot. Refit keeps the slots.
  int SlotOf(int id) const { return slots_[id]; }

  /// Appends to `out`, in increasing id order, the ids of the points with
  /// |x - q|^2 <= r2, except `exclude` (pass -1 for none).
  void RadiusQuery(const double* q, double r2, int exclude, std::vector<int>* out) const;

  /// Nearest point to q other than `exclude` among those with |x - q|^2 < bound2
  /// (pass infinity for no bound): returns its id (ties: the smallest id) and
  /// sets *d2; returns -1 when there is none.
  int Nearest(const double* q, int exclude, double bound2, double* d2) const;

  /// Depth-first branch-and-bound. `v.Visit(const Node&)` returns false to prune
  /// the node; `v.Point(slot)` is called for every point of a visited leaf.
  /// Children are visited nearer-to-`q` first.
  template <class Visitor>
  void Search(const double* q, Visitor& v) const {
    if (num_ == 0) return;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& nd = nodes_[stack[--top]];
      if (!v.Visit(nd)) continue;
      if (nd.left < 0) {
        for (int s = nd.begin; s < nd.end; ++s) v.Point(s);
        continue;
      }
      // Push the farther child first so the nearer one is visited first.
      const bool left_first = BoxDistance2(nodes_[nd.left], q) <= BoxDistance2(nodes_[nd.right], q);
      stack[top++] = left_first ? nd.right : nd.left;
      stack[top++] = left_first ? nd.left : nd.right;
    }
  }

  /// Branch-and-bound for several queries at once (the rows of A^r in the
  /// culling): a query pruned at a node stays pruned in its subtree, so deeper
  /// nodes and the points test only the queries still open.
  /// `v.Visit(const Node&, const int* open, int n_open, int* still_open)` writes
  /// the queries of `open` that the node cannot prune to `still_open` and
  /// returns their number (0 prunes the node); `v.Point(slot, const int* open,
  /// int n_open)` is called for every point of a visited leaf with the leaf's
  /// open queries. `pool` holds the first `n0` queries and must have room for
  /// PoolSize(n0) entries (lists of the nodes on the current path). Children
  /// are visited nearer-to-`q` first, as in Search.
  template <class Visitor>
  void SearchOpen(const double* q, Visitor& v, int* pool, int n0) const {
    if (num_ == 0 || n0 <= 0) return;
    struct Entry {
      int node, off, count;  // the parent's open list is pool[off, off + count)
    };
    Entry stack[128];
    int top = 0;
    stack[top++] = Entry{0, 0, n0};
    while (top > 0) {
      const Entry e = stack[--top];
      const Node& nd = nodes_[e.node];
      int* open = pool + e.off + e.count;
      const int count = v.Visit(nd, pool + e.off, e.count, open);
      if (count == 0) continue;
      if (nd.left < 0) {
        for (int s = nd.begin; s < nd.end; ++s) v.Point(s, open, count);
        continue;
      }
      const int off = e.off + e.count;
      const bool left_first = BoxDistance2(nodes_[nd.left], q) <= BoxDistance2(nodes_[nd.right], q);
      stack[top++] = Entry{left_first ? nd.right : nd.left, off, count};
      stack[top++] = Entry{left_first ? nd.left : nd.right, off, count};
    }
  }
  /// Entries SearchOpen needs in its pool for n0 queries: one list per level.
  int PoolSize(int n0) const { return (height_ + 2) * n0; }
  /// Levels of the tree (1 for a single leaf).
  int height() const { return height_; }

  /// Squared distance from q to the node's box (0 inside). Inline: every
  /// search calls it twice per internal node visited.
  double BoxDistance2(const Node& nd, const double* q) const {
    double d2 = 0.0;
    for (int a = 0; a < dim_; ++a) {
      const double e =
          q[a] < nd.lo[a] ? nd.lo[a] - q[a] : (q[a] > nd.hi[a] ? q[a] - nd.hi[a] : 0.0);
      d2 += e * e;
    }
    return d2;
  }
  /// Squared distance from q to the farthest corner of the node's box.
  double BoxFarDistance2(const Node& nd, const double* q) const;

 private:
  // Appends the subtree of slots [begin, end) to *out in depth-first order
  // (its root first) and returns the root's index in *out; raises *height.
  int BuildNode(int begin, int end, int depth, std::vector<Node>* out, int* height);
  // The node of slots [begin, end) without children.
  Node MakeNode(int begin, int end) const;
  // Orders ids_[begin, end) about its median along nd's widest side; returns the median slot.
  int Split(const Node& nd, int begin, int end);
  void OrientBox(int begin, int end, Node* nd) const;
  // Refit of the nodes [first, last) (a subtree, numbered depth-first), last to first.
  // Copies the points of slots [first, last) from `points` (by id).
  void GatherSlots(const double* points, int first, int last);
  void RefitNodes(int first, int last);
  template <int N>  // N = dim_, or 0: read dim_
  void RefitNodesOf(int first, int last);

  int dim_ = 2;
  int num_ = 0;
  int height_ = 0;
  const double* src_ = nullptr;  // valid during Build only
  std::vector<double> pts_;
  std::vector<int> ids_;
  std::vector<int> slots_;  // inverse of ids_
  std::vector<Node> nodes_;
  std::vector<Node> right_;  // the root's right subtree during a parallel Build
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_SPATIAL_INDEX_H_
