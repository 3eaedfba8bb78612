#include "tests/service/label_matching_pipeline.h"

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <string>

namespace sgalign::service::testing {
namespace {

Eigen::Vector3f Centroid(const SceneObject& o) {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (const Eigen::Vector3f& p : o.points.xyz) sum += p;
  return o.points.empty() ? sum : Eigen::Vector3f(sum / static_cast<float>(o.points.size()));
}

}  // namespace

Status LabelMatchingPipeline::Enter() const {
  ++calls_;
  std::unique_lock lock(mu_);
  ++waiting_;
  cv_.notify_all();
  const bool held = hold_left_ > 0;
  if (held) --hold_left_;
  const std::uint64_t opened = open_count_;
  cv_.wait(lock, [&] { return !closed_ && (!held || open_count_ != opened); });
  --waiting_;
  if (throw_left_ > 0) {
    --throw_left_;
    throw std::runtime_error(throw_what_);
  }
  if (fail_left_ > 0) {
    --fail_left_;
    return fail_status_;
  }
  return Status::Ok();
}

void LabelMatchingPipeline::Close() {
  std::lock_guard lock(mu_);
  closed_ = true;
}

void LabelMatchingPipeline::Open() {
  std::lock_guard lock(mu_);
  closed_ = false;
  ++open_count_;
  cv_.notify_all();
}

int LabelMatchingPipeline::waiting() const {
  std::lock_guard lock(mu_);
  return waiting_;
}

void LabelMatchingPipeline::FailNext(int n, Status status) {
  std::lock_guard lock(mu_);
  fail_left_ = n;
  fail_status_ = std::move(status);
}

void LabelMatchingPipeline::ThrowNext(int n, std::string what) {
  std::lock_guard lock(mu_);
  throw_left_ = n;
  throw_what_ = std::move(what);
}

void LabelMatchingPipeline::HoldNext(int n) {
  std::lock_guard lock(mu_);
  hold_left_ = n;
}

StatusOr<AlignResult> LabelMatchingPipeline::Align(const SceneGraph& source,
                                                   const SceneGraph& reference,
                                                   const AlignOptions& options) const {
  SGALIGN_RETURN_IF_ERROR(Enter());
  AlignResult result;
  int matched = 0;
  for (const SceneObject& s : source.objects) {
    NodeMatch m;
    m.src_id = s.id;
    for (const SceneObject& r : reference.objects) {
      m.candidates.push_back({r.id, r.label == s.label ? 1.F : 0.F});
    }
    std::stable_sort(
        m.candidates.begin(), m.candidates.end(),
        [](const MatchCandidate& a, const MatchCandidate& b) { return a.score > b.score; });
    if (static_cast<int>(m.candidates.size()) > options.top_k) {
      m.candidates.resize(static_cast<std::size_t>(options.top_k));
    }
    if (!m.candidates.empty() && m.candidates.front().score > 0.F) ++matched;
    result.matches.push_back(std::move(m));
  }
  result.alignment_score =
      reference.objects.empty()
          ? 0.F
          : static_cast<float>(matched) / static_cast<float>(reference.objects.size());
  result.overlapping = result.alignment_score > options.overlap_threshold;
  return result;
}

StatusOr<RegistrationResult> LabelMatchingPipeline::Register(const SceneGraph& source,
                                                             const SceneGraph& reference,
                                                             const RegisterOptions& options) const {
  SGALIGN_RETURN_IF_ERROR(Enter());
  (void)options;
  RegistrationResult result;
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();
  int pairs = 0;
  for (const SceneObject& s : source.objects) {
    for (const SceneObject& r : reference.objects) {
      if (r.label != s.label) continue;
      offset += Centroid(r) - Centroid(s);
      ++pairs;
      NodeMatch m;
      m.src_id = s.id;
      m.candidates.push_back({r.id, 1.F});
      result.matches_used.push_back(std::move(m));
      break;
    }
  }
  result.correspondences = pairs;
  result.inliers = pairs;
  if (pairs == 0) {
    result.failure_reason = "no object labels in common";
    return result;
  }
  result.success = true;
  result.inlier_ratio = 1.F;
  result.fitness = 1.F;
  result.transform.block<3, 1>(0, 3) = offset / static_cast<float>(pairs);
  return result;
}

StatusOr<MosaicScreening> LabelMatchingPipeline::ScreenMosaic(
    std::span<const SceneGraph* const> scenes, const MosaicOptions& options) const {
  SGALIGN_RETURN_IF_ERROR(Enter());
  constexpr int kWidth = 64;
  MosaicScreening out;
  std::vector<ScreeningEmbedding> embeddings;
  for (const SceneGraph* scene : scenes) {
    RowMatrixXf rows = RowMatrixXf::Zero(static_cast<Eigen::Index>(scene->objects.size()), kWidth);
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    std::size_t points = 0;
    for (std::size_t i = 0; i < scene->objects.size(); ++i) {
      const SceneObject& o = scene->objects[i];
      rows(static_cast<Eigen::Index>(i),
           static_cast<Eigen::Index>(std::hash<std::string>{}(o.label) % kWidth)) = 1.F;
      for (const Eigen::Vector3f& p : o.points.xyz) sum += p;
      points += o.points.size();
    }
    out.scene_centres.push_back(points > 0 ? Eigen::Vector3f(sum / static_cast<float>(points))
                                           : Eigen::Vector3f::Zero());
    embeddings.push_back(MakeScreeningEmbedding(rows));
  }
  std::vector<const ScreeningEmbedding*> pointers;
  for (const ScreeningEmbedding& e : embeddings) pointers.push_back(&e);
  SGALIGN_ASSIGN_OR_RETURN(out.pairs, ScreenPairs(pointers, options.screening));
  return out;
}

StatusOr<MosaicResult> LabelMatchingPipeline::CombineMosaic(
    int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
    std::span<const Eigen::Vector3f> scene_centres) const {
  SGALIGN_RETURN_IF_ERROR(Enter());
  if (options.method == MosaicMethod::kGlobal) {
    return CombineGlobal(num_scenes, edges, options.origin_index, options.pose_graph,
                         scene_centres);
  }
  MosaicResult result;
  result.poses.assign(static_cast<std::size_t>(num_scenes), std::nullopt);
  result.poses[static_cast<std::size_t>(options.origin_index)] = Eigen::Matrix4f::Identity();
  for (const MosaicEdge& e : edges) {
    if (e.ref_index == options.origin_index && e.registration.success) {
      result.poses[static_cast<std::size_t>(e.src_index)] = e.registration.transform;
    }
  }
  for (int i = 0; i < num_scenes; ++i) {
    if (!result.poses[static_cast<std::size_t>(i)]) result.unplaced.push_back(i);
  }
  result.edges = std::move(edges);
  return result;
}

}  // namespace sgalign::service::testing
