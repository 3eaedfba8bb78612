#include "sgalign/geometry/feature_matching.h"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <cstdint>
#include <optional>

#include <nanoflann.hpp>

namespace sgalign {
namespace {

// nanoflann's dataset concept over the rows of a descriptor matrix.
struct DescriptorSource {
  const FpfhDescriptors* rows = nullptr;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(rows->rows()); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*rows)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(dim));
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*unused*/) const {
    return false;
  }
};

using DescriptorTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, DescriptorSource>,
                                        DescriptorSource, kFpfhBins, std::uint32_t>;

struct Nearest2 {
  std::array<std::uint32_t, 2> index{};
  std::array<float, 2> d2{};  // squared distances
  std::size_t found = 0;
};

Nearest2 Query(const DescriptorTree& tree, const float* q, std::size_t k) {
  Nearest2 r;
  nanoflann::KNNResultSet<float, std::uint32_t> result(k);
  result.init(r.index.data(), r.d2.data());
  tree.findNeighbors(result, q, nanoflann::SearchParams());
  r.found = result.size();
  return r;
}

// One source row's match: nearest reference index and the two smallest squared distances.
struct RowMatch {
  std::uint32_t j = 0;
  float d1 = std::numeric_limits<float>::infinity();
  float d2 = std::numeric_limits<float>::infinity();
};

// Appends the correspondence of source row i if it passes the ratio and mutual tests.
void Emit(const LocalFeatures& source, const LocalFeatures& reference, std::uint32_t i,
          const RowMatch& m, bool has_second, bool mutual_ok, const FeatureMatchConfig& config,
          std::vector<PointCorrespondence>& out) {
  float score = 0.5F;
  if (has_second) {
    const float d1 = std::sqrt(std::max(0.F, m.d1));
    const float d2 = std::sqrt(std::max(0.F, m.d2));
    const float ratio = d2 > 0.F ? d1 / d2 : 1.F;
    if (ratio > config.max_ratio) return;
    score = 1.F - ratio;
  }
  if (!mutual_ok) return;
  out.push_back({source.points[i], reference.points[m.j], score});
}

std::vector<PointCorrespondence> MatchBruteForce(const LocalFeatures& source,
                                                 const LocalFeatures& reference,
                                                 const FeatureMatchConfig& config) {
  const Eigen::Index n = source.descriptors.rows();
  const Eigen::Index m = reference.descriptors.rows();
  const Eigen::VectorXf src_norm = source.descriptors.rowwise().squaredNorm();
  const Eigen::VectorXf ref_norm = reference.descriptors.rowwise().squaredNorm();
  std::vector<RowMatch> rows(static_cast<std::size_t>(n));
  // Per reference column: the nearest source row (for the mutual test).
  std::vector<float> col_best(static_cast<std::size_t>(m), std::numeric_limits<float>::infinity());
  std::vector<std::uint32_t> col_arg(static_cast<std::size_t>(m), 0);
  // Blocks of source rows keep the product small (256 x m floats). Row-major, so each source
  // row's distances are scanned contiguously with its best two kept in registers, and the
  // per-column minima are updated in one sequential sweep.
  constexpr Eigen::Index kBlock = 256;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> dots;
  float* cb = col_best.data();
  std::uint32_t* ca = col_arg.data();
  const float* rn = ref_norm.data();
  for (Eigen::Index b = 0; b < n; b += kBlock) {
    const Eigen::Index rows_in_block = std::min(kBlock, n - b);
    dots.noalias() = source.descriptors.middleRows(b, rows_in_block) * reference.descriptors.transpose();
    for (Eigen::Index r = 0; r < rows_in_block; ++r) {
      const float sn = src_norm(b + r);
      const float* dr = dots.data() + r * m;
      const auto row = static_cast<std::uint32_t>(b + r);
      float d1 = std::numeric_limits<float>::infinity();
      float d2 = d1;
      std::uint32_t arg = 0;
      for (Eigen::Index j = 0; j < m; ++j) {
        const float d = sn + rn[j] - 2.F * dr[j];
        if (d < d2) {
          if (d < d1) {
            d2 = d1;
            d1 = d;
            arg = static_cast<std::uint32_t>(j);
          } else {
            d2 = d;
          }
        }
        if (d < cb[j]) {
          cb[j] = d;
          ca[j] = row;
        }
      }
      rows[static_cast<std::size_t>(b + r)] = {arg, d1, d2};
    }
  }
  std::vector<PointCorrespondence> out;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto ui = static_cast<std::uint32_t>(i);
    const RowMatch& rm = rows[static_cast<std::size_t>(i)];
    const bool mutual_ok = !config.mutual || col_arg[rm.j] == ui;
    Emit(source, reference, ui, rm, m >= 2, mutual_ok, config, out);
  }
  return out;
}

std::vector<PointCorrespondence> MatchKdTree(const LocalFeatures& source,
                                             const LocalFeatures& reference,
                                             const FeatureMatchConfig& config) {
  std::vector<PointCorrespondence> out;
  const DescriptorSource ref_rows{&reference.descriptors};
  const DescriptorTree ref_tree(kFpfhBins, ref_rows, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const DescriptorSource src_rows{&source.descriptors};
  std::optional<DescriptorTree> src_tree;
  if (config.mutual) src_tree.emplace(kFpfhBins, src_rows, nanoflann::KDTreeSingleIndexAdaptorParams(16));

  // Row-major storage: row i is 33 contiguous floats.
  const auto row_ptr = [](const FpfhDescriptors& m, std::uint32_t i) {
    return m.data() + static_cast<std::ptrdiff_t>(i) * kFpfhBins;
  };
  const std::size_t k = reference.size() >= 2 ? 2 : 1;
  for (std::uint32_t i = 0; i < source.size(); ++i) {
    const Nearest2 nn = Query(ref_tree, row_ptr(source.descriptors, i), k);
    if (nn.found == 0) continue;
    const RowMatch rm{nn.index[0], nn.d2[0], nn.found == 2 ? nn.d2[1] : nn.d2[0]};
    bool mutual_ok = true;
    if (config.mutual) {
      const Nearest2 back = Query(*src_tree, row_ptr(reference.descriptors, rm.j), 1);
      mutual_ok = back.found != 0 && back.index[0] == i;
    }
    Emit(source, reference, i, rm, nn.found == 2, mutual_ok, config, out);
  }
  return out;
}

}  // namespace

std::vector<PointCorrespondence> MatchFeatures(const LocalFeatures& source,
                                               const LocalFeatures& reference,
                                               const FeatureMatchConfig& config) {
  if (source.empty() || reference.empty()) return {};
  const bool tree = config.search == FeatureSearch::kKdTree ||
                    (config.search == FeatureSearch::kAuto && source.size() > kKdTreeMinKeypoints &&
                     reference.size() > kKdTreeMinKeypoints);
  return tree ? MatchKdTree(source, reference, config) : MatchBruteForce(source, reference, config);
}

}  // namespace sgalign
