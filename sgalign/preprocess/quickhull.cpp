#include "sgalign/preprocess/hull_corners.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace sgalign::detail {
namespace {

constexpr std::int32_t kNone = -1;
constexpr double kConcavityFactor = 4.0;  // see LocallyConvex()

// A triangle, counter-clockwise seen from outside. Edge k runs v[k] -> v[k + 1 mod 3]; nb[k] is
// the face across it. Outside points form a singly linked list through Quickhull::next_.
struct Face {
  std::array<std::int32_t, 3> v{};
  std::array<std::int32_t, 3> nb{kNone, kNone, kNone};
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset = 0.0;
  std::int32_t outside_head = kNone;
  std::int32_t farthest = kNone;
  double farthest_distance = 0.0;
  std::uint32_t visible_stamp = 0;  // visited and visible in the current walk
  std::uint32_t forced_stamp = 0;   // taken into the visible region for the current eye
  bool alive = true;
};

// One face on the depth-first walk over the faces a new point sees.
struct WalkFrame {
  std::int32_t face;
  int edge;  // next edge to examine
  int left;  // edges left to examine
};

class Quickhull {
 public:
  Quickhull(std::span<const Eigen::Vector3d> points, double tolerance)
      : p_(points), eps_(tolerance), next_(points.size(), kNone) {}

  std::optional<std::vector<std::int32_t>> Run() {
    if (p_.size() < 4 || p_.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      return std::nullopt;
    }
    if (!InitialTetrahedron()) return std::nullopt;
    while (!pending_.empty()) {
      const std::int32_t f = pending_.back();
      pending_.pop_back();
      if (!faces_[Idx(f)].alive || faces_[Idx(f)].outside_head == kNone) continue;
      if (!AddPoint(f)) return std::nullopt;
    }
    if (!LocallyConvex()) return std::nullopt;
    return Corners();
  }

 private:
  static std::size_t Idx(std::int32_t i) { return static_cast<std::size_t>(i); }

  double Distance(const Face& f, std::int32_t point) const {
    return f.normal.dot(p_[Idx(point)]) - f.offset;
  }

  // Sets the plane of a face; false for a sliver (no well-defined normal).
  bool SetPlane(Face& f) const {
    const Eigen::Vector3d& a = p_[Idx(f.v[0])];
    const Eigen::Vector3d n = (p_[Idx(f.v[1])] - a).cross(p_[Idx(f.v[2])] - a);
    const double len = n.norm();
    if (!(len > std::numeric_limits<double>::min())) return false;
    f.normal = n / len;
    f.offset = f.normal.dot(a);
    return true;
  }

  void AddOutside(std::int32_t face, std::int32_t point, double distance) {
    Face& f = faces_[Idx(face)];
    if (f.outside_head == kNone) pending_.push_back(face);
    next_[Idx(point)] = f.outside_head;
    f.outside_head = point;
    if (f.farthest == kNone || distance > f.farthest_distance) {
      f.farthest = point;
      f.farthest_distance = distance;
    }
  }

  // Puts `point` in the outside set of the first face of `candidates` it is above by more than
  // the tolerance; false when it is above none of them.
  bool Assign(std::int32_t point, std::span<const std::int32_t> candidates) {
    for (const std::int32_t face : candidates) {
      const double d = Distance(faces_[Idx(face)], point);
      if (d > eps_) {
        AddOutside(face, point, d);
        return true;
      }
    }
    return false;
  }

  bool InitialTetrahedron() {
    // Extreme points along the axes; the most distant pair spans the first edge.
    std::array<std::int32_t, 6> extreme{};
    for (int axis = 0; axis < 3; ++axis) {
      std::int32_t lo = 0;
      std::int32_t hi = 0;
      for (std::int32_t i = 1; i < static_cast<std::int32_t>(p_.size()); ++i) {
        if (p_[Idx(i)][axis] < p_[Idx(lo)][axis]) lo = i;
        if (p_[Idx(i)][axis] > p_[Idx(hi)][axis]) hi = i;
      }
      extreme[Idx(2 * axis)] = lo;
      extreme[Idx(2 * axis + 1)] = hi;
    }
    std::int32_t a = extreme[0];
    std::int32_t b = extreme[1];
    double best = -1.0;
    for (int i = 0; i < 6; ++i) {
      for (int j = i + 1; j < 6; ++j) {
        const double d = (p_[Idx(extreme[Idx(i)])] - p_[Idx(extreme[Idx(j)])]).squaredNorm();
        if (d > best) {
          best = d;
          a = extreme[Idx(i)];
          b = extreme[Idx(j)];
        }
      }
    }
    const Eigen::Vector3d ab = (p_[Idx(b)] - p_[Idx(a)]).normalized();
    std::int32_t c = kNone;
    best = eps_;
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(p_.size()); ++i) {
      const Eigen::Vector3d ap = p_[Idx(i)] - p_[Idx(a)];
      const double d = (ap - ap.dot(ab) * ab).norm();
      if (d > best) {
        best = d;
        c = i;
      }
    }
    if (c == kNone) return false;
    const Eigen::Vector3d n = ab.cross(p_[Idx(c)] - p_[Idx(a)]).normalized();
    std::int32_t d_index = kNone;
    best = eps_;
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(p_.size()); ++i) {
      const double d = std::abs(n.dot(p_[Idx(i)] - p_[Idx(a)]));
      if (d > best) {
        best = d;
        d_index = i;
      }
    }
    if (d_index == kNone) return false;

    // Orient so that d lies below face (a, b, c).
    if (n.dot(p_[Idx(d_index)] - p_[Idx(a)]) > 0) std::swap(b, c);
    const std::int32_t d = d_index;
    // Faces and their neighbours, edge k of a face being v[k] -> v[k+1].
    faces_.resize(4);
    faces_[0].v = {a, b, c};
    faces_[1].v = {a, d, b};
    faces_[2].v = {b, d, c};
    faces_[3].v = {c, d, a};
    faces_[0].nb = {1, 2, 3};  // ab | bc | ca
    faces_[1].nb = {3, 2, 0};  // ad | db | ba
    faces_[2].nb = {1, 3, 0};  // bd | dc | cb
    faces_[3].nb = {2, 1, 0};  // cd | da | ac
    for (Face& f : faces_) {
      if (!SetPlane(f)) return false;
    }
    const std::array<std::int32_t, 4> all{0, 1, 2, 3};
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(p_.size()); ++i) {
      if (i == a || i == b || i == c || i == d) continue;
      (void)Assign(i, all);  // above no face: inside the tetrahedron
    }
    return true;
  }

  bool Visible(const Face& f, std::int32_t eye) const {
    return f.forced_stamp == add_stamp_ || Distance(f, eye) > eps_;
  }

  // Depth-first walk over the faces visible from `eye`, starting at `start`, collecting the
  // horizon edges in order around the visible region: (visible face, edge index).
  bool WalkVisibleRegion(std::int32_t eye, std::int32_t start) {
    ++stamp_;
    horizon_.clear();
    visible_.clear();
    stack_.clear();
    faces_[Idx(start)].visible_stamp = stamp_;
    visible_.push_back(start);
    stack_.push_back({start, 0, 3});
    while (!stack_.empty()) {
      WalkFrame& top = stack_.back();
      if (top.left == 0) {
        stack_.pop_back();
        continue;
      }
      const int k = top.edge;
      top.edge = (top.edge + 1) % 3;
      --top.left;
      const std::int32_t from = top.face;
      const std::int32_t opposite = faces_[Idx(from)].nb[Idx(k)];
      Face& of = faces_[Idx(opposite)];
      if (of.visible_stamp == stamp_) continue;
      if (Visible(of, eye)) {
        of.visible_stamp = stamp_;
        visible_.push_back(opposite);
        // Enter through the twin edge and examine the other two, in order.
        int twin = 0;
        while (of.nb[Idx(twin)] != from) {
          if (++twin == 3) return false;  // broken adjacency
        }
        stack_.push_back({opposite, (twin + 1) % 3, 2});  // may reallocate: `top` is dead
      } else {
        horizon_.push_back({from, k});
      }
    }
    return true;
  }

  // Adds the farthest outside point of face `start`: removes the faces it sees, and closes the
  // hole with a cone of new faces from the horizon to the point.
  bool AddPoint(std::int32_t start) {
    const std::int32_t eye = faces_[Idx(start)].farthest;
    ++add_stamp_;

    // The eye may lie up to the tolerance above a face it does not "see"; a cone face over the
    // horizon edge can then fold over that face's far vertex, a concavity that grows with the
    // face's size. Such a face is taken into the visible region (merged, as Qhull merges
    // concave facets) until every horizon edge is convex within the tolerance.
    constexpr int kMaxRepairRounds = 32;
    for (int round = 0;; ++round) {
      if (!WalkVisibleRegion(eye, start)) return false;
      bool expanded = false;
      for (const auto& [f, k] : horizon_) {
        const Face& vf = faces_[Idx(f)];
        const std::int32_t a = vf.v[Idx(k)];
        const std::int32_t b = vf.v[Idx((k + 1) % 3)];
        Face& g = faces_[Idx(vf.nb[Idx(k)])];
        std::int32_t c = g.v[0];
        for (const std::int32_t v : g.v) {
          if (v != a && v != b) c = v;
        }
        const Eigen::Vector3d n = (p_[Idx(b)] - p_[Idx(a)]).cross(p_[Idx(eye)] - p_[Idx(a)]);
        const double len = n.norm();
        if (!(len > std::numeric_limits<double>::min())) continue;  // a sliver: SetPlane fails
        if (n.dot(p_[Idx(c)] - p_[Idx(a)]) > eps_ * len) {
          g.forced_stamp = add_stamp_;
          expanded = true;
        }
      }
      if (!expanded) break;
      if (round == kMaxRepairRounds) return false;
    }

    // The horizon must be one simple loop: each edge starts where the previous one ends.
    const std::size_t m = horizon_.size();
    if (m < 3) return false;
    for (std::size_t i = 0; i < m; ++i) {
      const auto [f, k] = horizon_[i];
      const auto [g, l] = horizon_[(i + 1) % m];
      if (faces_[Idx(f)].v[Idx((k + 1) % 3)] != faces_[Idx(g)].v[Idx(l)]) return false;
    }
    loop_vertices_.clear();
    for (const auto& [f, k] : horizon_) loop_vertices_.push_back(faces_[Idx(f)].v[Idx(k)]);
    std::sort(loop_vertices_.begin(), loop_vertices_.end());
    if (std::adjacent_find(loop_vertices_.begin(), loop_vertices_.end()) != loop_vertices_.end()) {
      return false;
    }

    // The cone of new faces (a, b, eye), one per horizon edge a -> b.
    const auto first_new = static_cast<std::int32_t>(faces_.size());
    for (std::size_t i = 0; i < m; ++i) {
      const auto [f, k] = horizon_[i];
      Face nf;
      nf.v = {faces_[Idx(f)].v[Idx(k)], faces_[Idx(f)].v[Idx((k + 1) % 3)], eye};
      if (!SetPlane(nf)) return false;
      const std::int32_t self = first_new + static_cast<std::int32_t>(i);
      const std::int32_t outside_face = faces_[Idx(f)].nb[Idx(k)];
      nf.nb[0] = outside_face;
      nf.nb[1] = first_new + static_cast<std::int32_t>((i + 1) % m);
      nf.nb[2] = first_new + static_cast<std::int32_t>((i + m - 1) % m);
      Face& of = faces_[Idx(outside_face)];
      int twin = 0;
      while (of.nb[Idx(twin)] != f) {
        if (++twin == 3) return false;
      }
      of.nb[Idx(twin)] = self;
      faces_.push_back(nf);
    }

    // Retire the visible faces and hand their outside points to the new faces. A point above
    // none of them may still be above a face across the horizon: the eye may lie up to the
    // tolerance above such a face, and the cone then tilts over it (Qhull searches the horizon
    // too). Only a point above neither is inside the hull.
    new_faces_.resize(m);
    horizon_faces_.resize(m);
    for (std::size_t i = 0; i < m; ++i) {
      new_faces_[i] = first_new + static_cast<std::int32_t>(i);
      horizon_faces_[i] = faces_[Idx(new_faces_[i])].nb[0];
    }
    for (const std::int32_t f : visible_) {
      Face& vf = faces_[Idx(f)];
      vf.alive = false;
      std::int32_t point = vf.outside_head;
      vf.outside_head = kNone;
      while (point != kNone) {
        const std::int32_t next = next_[Idx(point)];
        if (point != eye && !Assign(point, new_faces_)) (void)Assign(point, horizon_faces_);
        point = next;
      }
    }
    return true;
  }

  // A closed surface that is convex at every edge is convex. Concavities up to a few times the
  // tolerance are the tolerance at work; a larger one means the construction went wrong.
  bool LocallyConvex() const {
    for (const Face& f : faces_) {
      if (!f.alive) continue;
      for (const std::int32_t j : f.nb) {
        const Face& g = faces_[Idx(j)];
        if (!g.alive) return false;
        for (const std::int32_t v : g.v) {
          if (Distance(f, v) > kConcavityFactor * eps_) return false;
        }
      }
    }
    return true;
  }

  // Two faces are coplanar when each one's vertices lie within the tolerance of the other's
  // plane.
  bool Coplanar(const Face& f, const Face& g) const {
    for (const std::int32_t v : f.v) {
      if (std::abs(Distance(g, v)) > eps_) return false;
    }
    for (const std::int32_t v : g.v) {
      if (std::abs(Distance(f, v)) > eps_) return false;
    }
    return true;
  }

  // A corner is a vertex whose incident faces lie in at least three different planes (faces
  // grouped by coplanarity with a group's first face). Vertices inside a flat region, or on a
  // straight crease between two, are not corners: Qhull's merged-facet semantics.
  std::vector<std::int32_t> Corners() const {
    // Incident faces of every vertex (compressed rows).
    std::vector<std::int32_t> start(p_.size() + 1, 0);
    for (const Face& f : faces_) {
      if (!f.alive) continue;
      for (const std::int32_t v : f.v) ++start[Idx(v) + 1];
    }
    for (std::size_t v = 0; v < p_.size(); ++v) start[v + 1] += start[v];
    std::vector<std::int32_t> incident(Idx(start.back()));
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < faces_.size(); ++i) {
      if (!faces_[i].alive) continue;
      for (const std::int32_t v : faces_[i].v) {
        incident[Idx(fill[Idx(v)]++)] = static_cast<std::int32_t>(i);
      }
    }
    std::vector<std::int32_t> corners;
    for (std::size_t v = 0; v < p_.size(); ++v) {
      std::array<const Face*, 3> planes{};
      int num_planes = 0;
      for (std::int32_t k = start[v]; k < start[v + 1] && num_planes < 3; ++k) {
        const Face& f = faces_[Idx(incident[Idx(k)])];
        bool grouped = false;
        for (int r = 0; r < num_planes && !grouped; ++r) grouped = Coplanar(f, *planes[Idx(r)]);
        if (!grouped) planes[Idx(num_planes++)] = &f;
      }
      if (num_planes >= 3) corners.push_back(static_cast<std::int32_t>(v));
    }
    return corners;
  }

  std::span<const Eigen::Vector3d> p_;
  double eps_;
  std::vector<std::int32_t> next_;
  std::vector<Face> faces_;
  std::vector<std::int32_t> pending_;
  std::uint32_t stamp_ = 0;      // one per walk over the visible region
  std::uint32_t add_stamp_ = 0;  // one per added point
  std::vector<std::pair<std::int32_t, int>> horizon_;
  std::vector<std::int32_t> visible_;
  std::vector<std::int32_t> loop_vertices_;
  std::vector<std::int32_t> new_faces_;
  std::vector<std::int32_t> horizon_faces_;
  std::vector<WalkFrame> stack_;
};

}  // namespace

std::optional<std::vector<std::int32_t>> QuickhullCorners(std::span<const Eigen::Vector3d> points,
                                                          double tolerance) {
  return Quickhull(points, tolerance).Run();
}

}  // namespace sgalign::detail
