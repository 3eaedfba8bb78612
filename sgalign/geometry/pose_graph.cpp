#include "sgalign/geometry/pose_graph.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Geometry>

namespace sgalign {
namespace {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

constexpr double kDegToRad = std::numbers::pi / 180.0;

double AngleDeg(const Matrix3d& r) {
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDegToRad;
}

Matrix4d Inverse(const Matrix4d& m) {
  Matrix4d out = Matrix4d::Identity();
  out.topLeftCorner<3, 3>() = m.topLeftCorner<3, 3>().transpose();
  out.topRightCorner<3, 1>() = -out.topLeftCorner<3, 3>() * m.topRightCorner<3, 1>();
  return out;
}

Vector3d Apply(const Matrix4d& m, const Vector3d& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

// Union-find over scene indices.
class Components {
 public:
  explicit Components(int n) : parent_(static_cast<std::size_t>(n)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int Find(int i) {
    while (parent_[static_cast<std::size_t>(i)] != i) {
      int& p = parent_[static_cast<std::size_t>(i)];
      p = parent_[static_cast<std::size_t>(p)];
      i = p;
    }
    return i;
  }
  void Join(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

// The residual of one edge for Ceres: 3 rotation (angle-axis of T^-1 P_ref^-1 P_src, over the
// rotation scale) + 3 translation (the moved source centre's disagreement, over its scale). A
// scene's rotation is Delta(rot) * R0 with R0 its rotation before the round: Delta is a rotation
// about z (kRotationDof = 1, the 4-DoF model) or any rotation (3, angle-axis).
template <int kRotationDof>
struct EdgeCost {
  Matrix3d r0_src, r0_ref, r_meas;
  Vector3d t_meas, centre;
  double inv_sigma_t = 1.0;
  double inv_sigma_r = 1.0;

  template <typename T>
  static Eigen::Matrix<T, 3, 3> Delta(const T* rot) {
    Eigen::Matrix<T, 3, 3> d;
    if constexpr (kRotationDof == 1) {
      using std::cos;
      using std::sin;
      const T c = cos(rot[0]);
      const T s = sin(rot[0]);
      const T zero(0.0);
      const T one(1.0);
      d << c, -s, zero, s, c, zero, zero, zero, one;
    } else {
      ceres::AngleAxisToRotationMatrix(rot, d.data());  // column-major, as Eigen stores it
    }
    return d;
  }

  template <typename T>
  bool operator()(const T* rot_ref, const T* t_ref, const T* rot_src, const T* t_src,
                  T* residual) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    const M3 r_ref = Delta(rot_ref) * r0_ref.cast<T>();
    const M3 r_src = Delta(rot_src) * r0_src.cast<T>();
    const Eigen::Map<const V3> tr(t_ref);
    const Eigen::Map<const V3> ts(t_src);
    const M3 r_pred = r_ref.transpose() * r_src;
    const V3 t_pred = r_ref.transpose() * (ts - tr);
    const M3 r_err = r_meas.cast<T>().transpose() * r_pred;
    T aa[3];
    ceres::RotationMatrixToAngleAxis(r_err.data(), aa);
    const V3 c = centre.cast<T>();
    const V3 d = r_pred * c + t_pred - (r_meas.cast<T>() * c + t_meas.cast<T>());
    for (int k = 0; k < 3; ++k) {
      residual[k] = aa[k] * T(inv_sigma_r);
      residual[3 + k] = d[k] * T(inv_sigma_t);
    }
    return true;
  }
};

class PoseGraphSolver {
 public:
  PoseGraphSolver(int n, std::span<const PoseGraphEdge> edges, const PoseGraphConfig& config,
                  std::vector<Vector3d> centres)
      : n_(n),
        edges_(edges),
        config_(config),
        centres_(std::move(centres)),
        poses_(static_cast<std::size_t>(n), Matrix4d::Identity()),
        tree_(static_cast<std::size_t>(n), -1),
        kept_(edges.size(), false),
        trusted_(edges.size(), false),
        adjacent_(static_cast<std::size_t>(n)) {
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      adjacent_[static_cast<std::size_t>(edges_[e].src_index)].push_back(static_cast<int>(e));
      adjacent_[static_cast<std::size_t>(edges_[e].ref_index)].push_back(static_cast<int>(e));
      transforms_.push_back(edges_[e].transform.cast<double>());
    }
  }

  // Step 1 for every growth tree: the origin's first, then one per remaining scene.
  void Grow(int origin) {
    MarkTrustedEdges();
    GrowFrom(origin);
    for (int s = 0; s < n_; ++s) {
      if (tree_[static_cast<std::size_t>(s)] < 0) GrowFrom(s);
    }
  }

  // Step 1b: a scene placed early by one edge (every neighbour of a root starts with a single
  // proposal) may have been placed by a wrong edge that later scenes contradict. Each scene
  // proposes itself again from all its placed neighbours; when a larger agreeing cluster than
  // the one its pose has now exists, the scene moves there. Until nothing moves.
  void Revote() {
    for (int pass = 0; pass < 2 * n_ + 1; ++pass) {
      bool moved = false;
      for (int s = 0; s < n_; ++s) {
        const int root = tree_[static_cast<std::size_t>(s)];
        if (root < 0 || root == s) continue;
        Candidate best = BestCluster(s, root);
        int support = 0;
        for (int e : adjacent_[static_cast<std::size_t>(s)]) {
          const int other = Other(static_cast<std::size_t>(e), s);
          if (tree_[static_cast<std::size_t>(other)] != root) continue;
          if (best.trusted && !trusted_[static_cast<std::size_t>(e)]) continue;
          if (Agree(poses_[static_cast<std::size_t>(s)], Proposal(static_cast<std::size_t>(e), s),
                    s))
            ++support;
        }
        if (best.size > support) {
          poses_[static_cast<std::size_t>(s)] = best.pose;
          moved = true;
        }
      }
      if (!moved) break;
    }
    Recheck();
  }

  // Steps 2 and 3. Returns the first solver error.
  Status Optimise() {
    Revote();
    bool changed = true;
    while (changed) {
      SGALIGN_RETURN_IF_ERROR(SolveRound());
      changed = Recheck();
      if (changed && rounds_ >= config_.max_rounds) {
        SGALIGN_RETURN_IF_ERROR(SolveRound());  // the poses of the final set of edges
        break;
      }
    }
    CutUnverifiedLinks();
    return Status::Ok();
  }

  // Step 4: a kept edge that no loop verifies (untrusted) and that alone joins two groups of
  // scenes (a bridge of the kept edges) is rejected when both groups have more than
  // max_unverified_attach scenes: two rooms joined by one look-alike registration would
  // otherwise share a frame, and nothing could tell. Cutting a bridge moves no pose (no loop
  // runs through it), so no new solve is needed.
  void CutUnverifiedLinks() {
    const auto n = static_cast<std::size_t>(n_);
    std::vector<int> order(n, -1);
    std::vector<int> low(n, 0);
    std::vector<int> size(n, 1);
    std::vector<std::pair<std::size_t, int>> bridges;  // (edge, scene on the far side)
    int clock = 0;
    std::vector<int> members;
    // Tarjan's bridges over the kept edges; subtree sizes give the two sides of each bridge.
    const std::function<void(int, int)> visit = [&](int s, int via) {
      order[static_cast<std::size_t>(s)] = low[static_cast<std::size_t>(s)] = clock++;
      members.push_back(s);
      for (int e : adjacent_[static_cast<std::size_t>(s)]) {
        if (!kept_[static_cast<std::size_t>(e)] || e == via) continue;
        const int t = Other(static_cast<std::size_t>(e), s);
        const auto ti = static_cast<std::size_t>(t);
        if (order[ti] < 0) {
          visit(t, e);
          size[static_cast<std::size_t>(s)] += size[ti];
          low[static_cast<std::size_t>(s)] = std::min(low[static_cast<std::size_t>(s)], low[ti]);
          if (low[ti] > order[static_cast<std::size_t>(s)])
            bridges.emplace_back(static_cast<std::size_t>(e), t);
        } else {
          low[static_cast<std::size_t>(s)] = std::min(low[static_cast<std::size_t>(s)], order[ti]);
        }
      }
    };
    for (int s = 0; s < n_; ++s) {
      if (order[static_cast<std::size_t>(s)] >= 0) continue;
      members.clear();
      const std::size_t first_bridge = bridges.size();
      visit(s, -1);
      const int total = static_cast<int>(members.size());
      for (std::size_t b = first_bridge; b < bridges.size(); ++b) {
        const auto [e, far] = bridges[b];
        const int far_side = size[static_cast<std::size_t>(far)];
        if (!trusted_[e] && std::min(far_side, total - far_side) > config_.max_unverified_attach)
          kept_[e] = false;
      }
    }
  }

  PoseGraphResult Result(int origin) {
    PoseGraphResult out;
    out.rounds = rounds_;
    out.iterations = iterations_;
    out.final_cost = final_cost_;
    out.kept = kept_;
    for (std::size_t e = 0; e < edges_.size(); ++e) out.residuals.push_back(Residual(e));
    Components comps = KeptComponents();
    // Component roots: the origin for its own, else the lowest index (Find gives the lowest).
    std::vector<int> number(static_cast<std::size_t>(n_), -1);
    const int origin_root = comps.Find(origin);
    number[static_cast<std::size_t>(origin_root)] = 0;
    int next = 1;
    for (int s = 0; s < n_; ++s) {
      const int r = comps.Find(s);
      if (number[static_cast<std::size_t>(r)] < 0) number[static_cast<std::size_t>(r)] = next++;
    }
    out.poses.assign(static_cast<std::size_t>(n_), std::nullopt);
    for (int s = 0; s < n_; ++s) {
      const int r = comps.Find(s);
      const int root = r == origin_root ? origin : r;
      const Matrix4d pose =
          Inverse(poses_[static_cast<std::size_t>(root)]) * poses_[static_cast<std::size_t>(s)];
      out.component.push_back(number[static_cast<std::size_t>(r)]);
      out.component_poses.push_back(pose.cast<float>());
      if (r == origin_root) out.poses[static_cast<std::size_t>(s)] = pose.cast<float>();
    }
    return out;
  }

 private:
  // The pose edge e proposes for scene `scene` from its other, placed end.
  Matrix4d Proposal(std::size_t e, int scene) const {
    const PoseGraphEdge& edge = edges_[e];
    const Matrix4d& t = transforms_[e];
    if (edge.src_index == scene) return poses_[static_cast<std::size_t>(edge.ref_index)] * t;
    return poses_[static_cast<std::size_t>(edge.src_index)] * Inverse(t);
  }

  bool Agree(const Matrix4d& a, const Matrix4d& b, int scene) const {
    const Vector3d& c = centres_[static_cast<std::size_t>(scene)];
    const Matrix3d r = a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>();
    return AngleDeg(r) <= config_.max_rotation_residual_deg &&
           (Apply(a, c) - Apply(b, c)).norm() <= config_.max_translation_residual;
  }

  bool Within(const EdgeResidual& r) const {
    return r.evaluated && r.rotation_deg <= config_.max_rotation_residual_deg &&
           r.translation_m <= config_.max_translation_residual;
  }

  int Other(std::size_t e, int scene) const {
    const PoseGraphEdge& edge = edges_[e];
    return edge.src_index == scene ? edge.ref_index : edge.src_index;
  }

  // A scene's best agreeing cluster of proposals from placed neighbours in `root`'s tree.
  struct Candidate {
    int size = 0;
    double weight = 0.0;
    Matrix4d pose = Matrix4d::Identity();
    std::vector<int> cluster;  // edge indices
    bool trusted = false;      // the proposals were the trusted edges'
    int proposals = 0;
  };
  // Proposals come from the scene's trusted edges (those on a consistent triangle) when it has
  // any to the tree, else from all its edges to the tree (`trusted` says which).
  Candidate BestCluster(int scene, int root) const {
    Candidate best;
    std::vector<std::pair<int, Matrix4d>> proposals;
    best.trusted = false;
    for (int e : adjacent_[static_cast<std::size_t>(scene)]) {
      const int other = Other(static_cast<std::size_t>(e), scene);
      if (tree_[static_cast<std::size_t>(other)] == root && trusted_[static_cast<std::size_t>(e)])
        best.trusted = true;
    }
    for (int e : adjacent_[static_cast<std::size_t>(scene)]) {
      const int other = Other(static_cast<std::size_t>(e), scene);
      if (tree_[static_cast<std::size_t>(other)] != root) continue;
      if (best.trusted && !trusted_[static_cast<std::size_t>(e)]) continue;
      proposals.emplace_back(e, Proposal(static_cast<std::size_t>(e), scene));
    }
    for (const auto& [e, pose] : proposals) {
      Candidate c;
      c.trusted = best.trusted;
      c.pose = pose;
      for (const auto& [f, other_pose] : proposals) {
        if (!Agree(pose, other_pose, scene)) continue;
        ++c.size;
        c.weight += edges_[static_cast<std::size_t>(f)].weight;
        c.cluster.push_back(f);
      }
      // The proposal of the heaviest edge among equals stands for its cluster.
      if (c.size > best.size || (c.size == best.size && c.weight > best.weight))
        best = std::move(c);
    }
    best.proposals = static_cast<int>(proposals.size());
    return best;
  }

  // The transform from frame `from` to frame `to` along edge e (one of its ends each).
  Matrix4d Along(std::size_t e, int from) const {
    return edges_[e].src_index == from ? transforms_[e] : Inverse(transforms_[e]);
  }

  // The cycle-consistency check: an edge is trusted when, with two other edges, it closes a loop
  // i -> j -> k -> i whose composition is the identity within 1.5 times the bounds, or failing
  // that a loop of four, i -> j -> l -> k -> i, within 2 times the bounds (a wrong edge would
  // need a second wrong edge that cancels it).
  void MarkTrustedEdges() {
    std::unordered_map<std::uint64_t, int> edge_of;  // (min, max) scene pair -> an edge
    const auto key = [](int a, int b) {
      return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
             static_cast<std::uint32_t>(std::max(a, b));
    };
    for (std::size_t e = 0; e < edges_.size(); ++e)
      edge_of.emplace(key(edges_[e].src_index, edges_[e].ref_index), static_cast<int>(e));
    const auto closes = [&](const Matrix4d& loop, const Vector3d& c, double factor) {
      return AngleDeg(loop.topLeftCorner<3, 3>()) <= factor * config_.max_rotation_residual_deg &&
             (Apply(loop, c) - c).norm() <= factor * config_.max_translation_residual;
    };
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const int i = edges_[e].src_index;
      const int j = edges_[e].ref_index;
      const Vector3d& c = centres_[static_cast<std::size_t>(i)];
      const Matrix4d ij = Along(e, i);
      for (int g : adjacent_[static_cast<std::size_t>(i)]) {  // g: i - k
        const int k = Other(static_cast<std::size_t>(g), i);
        if (k == j) continue;
        auto f = edge_of.find(key(j, k));
        if (f == edge_of.end()) continue;
        const Matrix4d loop = Along(static_cast<std::size_t>(g), k) *
                              Along(static_cast<std::size_t>(f->second), j) * ij;
        if (closes(loop, c, 1.5)) {
          trusted_[e] = true;
          break;
        }
      }
      if (trusted_[e]) continue;
      for (int g : adjacent_[static_cast<std::size_t>(i)]) {  // g: i - k
        const int k = Other(static_cast<std::size_t>(g), i);
        if (k == j) continue;
        const Matrix4d ki = Along(static_cast<std::size_t>(g), k);
        for (int h : adjacent_[static_cast<std::size_t>(j)]) {  // h: j - l
          const int l = Other(static_cast<std::size_t>(h), j);
          if (l == i || l == k) continue;
          auto f = edge_of.find(key(l, k));
          if (f == edge_of.end()) continue;
          const Matrix4d loop = ki * Along(static_cast<std::size_t>(f->second), l) *
                                Along(static_cast<std::size_t>(h), j) * ij;
          if (closes(loop, c, 2.0)) {
            trusted_[e] = true;
            break;
          }
        }
        if (trusted_[e]) break;
      }
    }
  }

  void GrowFrom(int root) {
    tree_[static_cast<std::size_t>(root)] = root;
    poses_[static_cast<std::size_t>(root)] = Matrix4d::Identity();
    // Per unplaced scene next to the tree, its best cluster; refreshed when a neighbour joins.
    std::vector<std::optional<Candidate>> frontier(static_cast<std::size_t>(n_));
    const auto refresh_neighbours = [&](int placed) {
      for (int e : adjacent_[static_cast<std::size_t>(placed)]) {
        const int other = Other(static_cast<std::size_t>(e), placed);
        if (tree_[static_cast<std::size_t>(other)] < 0)
          frontier[static_cast<std::size_t>(other)] = BestCluster(other, root);
      }
    };
    refresh_neighbours(root);
    for (;;) {
      int pick = -1;
      for (int s = 0; s < n_; ++s) {
        const auto& c = frontier[static_cast<std::size_t>(s)];
        if (!c || c->size == 0) continue;
        if (pick < 0) {
          pick = s;
          continue;
        }
        const Candidate& b = *frontier[static_cast<std::size_t>(pick)];
        if (std::tie(c->trusted, c->size, c->weight) > std::tie(b.trusted, b.size, b.weight))
          pick = s;
      }
      if (pick < 0) break;
      Candidate chosen = std::move(*frontier[static_cast<std::size_t>(pick)]);
      frontier[static_cast<std::size_t>(pick)].reset();
      tree_[static_cast<std::size_t>(pick)] = root;
      poses_[static_cast<std::size_t>(pick)] = chosen.pose;
      for (int e : chosen.cluster) kept_[static_cast<std::size_t>(e)] = true;
      refresh_neighbours(pick);
    }
  }

  Components KeptComponents() const {
    Components comps(n_);
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      if (kept_[e]) comps.Join(edges_[e].src_index, edges_[e].ref_index);
    }
    return comps;
  }

  EdgeResidual Residual(std::size_t e) const {
    const PoseGraphEdge& edge = edges_[e];
    const auto src = static_cast<std::size_t>(edge.src_index);
    const auto ref = static_cast<std::size_t>(edge.ref_index);
    if (tree_[src] < 0 || tree_[src] != tree_[ref]) return {};
    return EdgeResidualUnder(poses_[src], poses_[ref], transforms_[e], centres_[src]);
  }

  // Step 3: every edge whose ends share a frame, against the poses. True when a decision changed.
  bool Recheck() {
    bool changed = false;
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const bool keep = Within(Residual(e));
      if (keep != kept_[e]) changed = true;
      kept_[e] = keep;
    }
    return changed;
  }

  template <int kDof>
  void AddEdge(ceres::Problem& problem, std::size_t e, std::vector<std::array<double, 3>>& rot,
               std::vector<std::array<double, 3>>& trans) const {
    const PoseGraphEdge& edge = edges_[e];
    const auto src = static_cast<std::size_t>(edge.src_index);
    const auto ref = static_cast<std::size_t>(edge.ref_index);
    auto* cost = new EdgeCost<kDof>();
    cost->r0_src = poses_[src].topLeftCorner<3, 3>();
    cost->r0_ref = poses_[ref].topLeftCorner<3, 3>();
    cost->r_meas = transforms_[e].topLeftCorner<3, 3>();
    cost->t_meas = transforms_[e].topRightCorner<3, 1>();
    cost->centre = centres_[src];
    cost->inv_sigma_t = 1.0 / config_.translation_sigma;
    cost->inv_sigma_r = 1.0 / (config_.rotation_sigma_deg * kDegToRad);
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<EdgeCost<kDof>, 6, kDof, 3, kDof, 3>(cost),
        new ceres::CauchyLoss(config_.loss_scale), rot[ref].data(), trans[ref].data(),
        rot[src].data(), trans[src].data());
  }

  Status SolveRound() {
    ++rounds_;
    const std::size_t n = static_cast<std::size_t>(n_);
    std::vector<std::array<double, 3>> rot(n, {0.0, 0.0, 0.0});
    std::vector<std::array<double, 3>> trans(n);
    for (std::size_t s = 0; s < n; ++s) {
      for (int k = 0; k < 3; ++k) trans[s][static_cast<std::size_t>(k)] = poses_[s](k, 3);
    }
    ceres::Problem problem;
    const bool rigid = config_.model == PoseGraphModel::kRigid;
    int blocks = 0;
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      if (!kept_[e]) continue;
      if (rigid) {
        AddEdge<3>(problem, e, rot, trans);
      } else {
        AddEdge<1>(problem, e, rot, trans);
      }
      ++blocks;
    }
    if (blocks == 0) return Status::Ok();
    // One fixed pose per component of the kept edges (its lowest index) fixes the gauge.
    Components comps = KeptComponents();
    for (int s = 0; s < n_; ++s) {
      const auto i = static_cast<std::size_t>(s);
      if (comps.Find(s) != s || !problem.HasParameterBlock(trans[i].data())) continue;
      problem.SetParameterBlockConstant(rot[i].data());
      problem.SetParameterBlockConstant(trans[i].data());
    }
    ceres::Solver::Options options;
    options.max_num_iterations = config_.max_iterations;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    } else {
      options.linear_solver_type = ceres::DENSE_QR;
    }
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      return Internal("pose graph: the solver failed: {}", summary.message);
    }
    iterations_ += static_cast<int>(summary.iterations.size());
    final_cost_ = summary.final_cost;
    for (std::size_t s = 0; s < n; ++s) {
      Eigen::Matrix3d delta;
      if (rigid) {
        ceres::AngleAxisToRotationMatrix(rot[s].data(), delta.data());
      } else {
        delta = Eigen::AngleAxisd(rot[s][0], Vector3d::UnitZ()).toRotationMatrix();
      }
      poses_[s].topLeftCorner<3, 3>() = delta * poses_[s].topLeftCorner<3, 3>();
      for (int k = 0; k < 3; ++k) poses_[s](k, 3) = trans[s][static_cast<std::size_t>(k)];
    }
    return Status::Ok();
  }

  const int n_;
  const std::span<const PoseGraphEdge> edges_;
  const PoseGraphConfig& config_;
  const std::vector<Vector3d> centres_;
  std::vector<Matrix4d> transforms_;        // per edge, in double
  std::vector<Matrix4d> poses_;             // per scene, in the frame of its growth tree's root
  std::vector<int> tree_;                   // per scene, the root of its growth tree (-1: none yet)
  std::vector<bool> kept_;                  // per edge
  std::vector<bool> trusted_;               // per edge: on a consistent triangle
  std::vector<std::vector<int>> adjacent_;  // per scene, its edges
  int rounds_ = 0;
  int iterations_ = 0;
  double final_cost_ = 0.0;
};

}  // namespace

Status ValidatePoseGraphConfig(const PoseGraphConfig& c) {
  const auto positive = [](float v) { return std::isfinite(v) && v > 0.F; };
  if (!positive(c.max_translation_residual) || !positive(c.max_rotation_residual_deg))
    return InvalidArgument("pose graph: the residual bounds must be > 0 (got {} m, {} deg)",
                           c.max_translation_residual, c.max_rotation_residual_deg);
  if (!positive(c.translation_sigma) || !positive(c.rotation_sigma_deg) || !positive(c.loss_scale))
    return InvalidArgument("pose graph: sigmas and loss scale must be > 0 (got {} m, {} deg, {})",
                           c.translation_sigma, c.rotation_sigma_deg, c.loss_scale);
  if (c.max_unverified_attach < 0)
    return InvalidArgument("pose graph: max_unverified_attach must be >= 0 (got {})",
                           c.max_unverified_attach);
  if (c.min_consistent_pairs < 0 || c.min_consistent_pairs > 1000)
    return InvalidArgument("pose graph: min_consistent_pairs must be in [0, 1000] (got {})",
                           c.min_consistent_pairs);
  if (c.max_rounds < 1 || c.max_iterations < 1)
    return InvalidArgument("pose graph: max_rounds and max_iterations must be >= 1 (got {}, {})",
                           c.max_rounds, c.max_iterations);
  return Status::Ok();
}

EdgeResidual EdgeResidualUnder(const Matrix4d& src_pose, const Matrix4d& ref_pose,
                               const Matrix4d& transform, const Vector3d& src_centre) {
  const Matrix4d predicted = Inverse(ref_pose) * src_pose;
  EdgeResidual r;
  r.evaluated = true;
  r.rotation_deg = static_cast<float>(
      AngleDeg(predicted.topLeftCorner<3, 3>().transpose() * transform.topLeftCorner<3, 3>()));
  r.translation_m =
      static_cast<float>((Apply(predicted, src_centre) - Apply(transform, src_centre)).norm());
  return r;
}

StatusOr<PoseGraphResult> OptimisePoseGraph(int num_scenes, std::span<const PoseGraphEdge> edges,
                                            int origin, const PoseGraphConfig& config,
                                            std::span<const Eigen::Vector3f> scene_centres) {
  if (num_scenes < 1)
    return InvalidArgument("pose graph: num_scenes must be >= 1 (got {})", num_scenes);
  if (origin < 0 || origin >= num_scenes)
    return InvalidArgument("pose graph: origin {} outside [0, {})", origin, num_scenes);
  SGALIGN_RETURN_IF_ERROR(ValidatePoseGraphConfig(config));
  if (!scene_centres.empty() && scene_centres.size() != static_cast<std::size_t>(num_scenes))
    return InvalidArgument("pose graph: {} scene centres for {} scenes", scene_centres.size(),
                           num_scenes);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const PoseGraphEdge& edge = edges[e];
    if (edge.src_index < 0 || edge.src_index >= num_scenes || edge.ref_index < 0 ||
        edge.ref_index >= num_scenes)
      return InvalidArgument("pose graph: edge {} ({} -> {}) has a scene index outside [0, {})", e,
                             edge.src_index, edge.ref_index, num_scenes);
    if (edge.src_index == edge.ref_index)
      return InvalidArgument("pose graph: edge {} joins scene {} to itself", e, edge.src_index);
    if (!edge.transform.allFinite() || !std::isfinite(edge.weight))
      return InvalidArgument("pose graph: edge {} ({} -> {}) is not finite", e, edge.src_index,
                             edge.ref_index);
  }
  std::vector<Vector3d> centres(static_cast<std::size_t>(num_scenes), Vector3d::Zero());
  for (std::size_t s = 0; s < scene_centres.size(); ++s) {
    if (!scene_centres[s].allFinite())
      return InvalidArgument("pose graph: scene centre {} is not finite", s);
    centres[s] = scene_centres[s].cast<double>();
  }
  PoseGraphSolver solver(num_scenes, edges, config, std::move(centres));
  solver.Grow(origin);
  SGALIGN_RETURN_IF_ERROR(solver.Optimise());
  return solver.Result(origin);
}

}  // namespace sgalign
