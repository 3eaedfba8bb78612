#include "tests/service/redis/scripted_pipeline.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

namespace sgalign::testing {
namespace {

bool HasLabel(const SceneGraph& scene, std::string_view label) {
  return std::any_of(scene.objects.begin(), scene.objects.end(),
                     [&](const SceneObject& object) { return object.label == label; });
}

}  // namespace

Status ScriptedPipeline::Act(const SceneGraph& source) const {
  // SIGKILL rather than abort(): the process dies at once, as under the OOM killer, and
  // leaves no core file behind.
  if (HasLabel(source, "crash")) raise(SIGKILL);
  if (HasLabel(source, "unavailable")) {
    return {StatusCode::kUnavailable, "scripted: the model server is unavailable"};
  }
  if (HasLabel(source, "slow")) std::this_thread::sleep_for(slow_);
  return Status::Ok();
}

StatusOr<AlignResult> ScriptedPipeline::Align(const SceneGraph& source, const SceneGraph& reference,
                                              const AlignOptions& options) const {
  SGALIGN_RETURN_IF_ERROR(Act(source));
  AlignResult result;
  const std::size_t n = std::min(source.objects.size(), reference.objects.size());
  for (std::size_t i = 0; i < source.objects.size(); ++i) {
    NodeMatch match;
    match.src_id = source.objects[i].id;
    if (i < n) match.candidates.push_back({reference.objects[i].id, 1.0F});
    result.matches.push_back(std::move(match));
  }
  result.alignment_score =
      reference.objects.empty()
          ? 0.F
          : static_cast<float>(n) / static_cast<float>(reference.objects.size());
  result.overlapping = result.alignment_score > options.overlap_threshold;
  result.match_ms = static_cast<double>(getpid());
  return result;
}

StatusOr<RegistrationResult> ScriptedPipeline::Register(const SceneGraph& source,
                                                        const SceneGraph& reference,
                                                        const RegisterOptions& options) const {
  (void)options;
  SGALIGN_RETURN_IF_ERROR(Act(source));
  RegistrationResult result;
  result.success = true;
  result.inliers = static_cast<int>(std::min(source.objects.size(), reference.objects.size()));
  result.correspondences = result.inliers;
  result.inlier_ratio = 1.F;
  result.fitness = 1.F;
  result.elapsed_ms = static_cast<double>(getpid());
  return result;
}

StatusOr<MosaicScreening> ScriptedPipeline::ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                                         const MosaicOptions& /*options*/) const {
  MosaicScreening out;
  const int n = static_cast<int>(scenes.size());
  out.pairs.screened_pairs = static_cast<std::int64_t>(n) * (n - 1) / 2;
  for (int i = 0; i + 1 < n; ++i) {
    out.pairs.candidates.push_back({i, i + 1, 1.F});
    if (i + 2 < n) out.pairs.candidates.push_back({i, i + 2, 1.F});
  }
  out.scene_centres.assign(scenes.size(), Eigen::Vector3f::Zero());
  return out;
}

StatusOr<MosaicResult> ScriptedPipeline::CombineMosaic(
    int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
    std::span<const Eigen::Vector3f> scene_centres) const {
  if (options.method == MosaicMethod::kGlobal) {
    return CombineGlobal(num_scenes, edges, options.origin_index, options.pose_graph,
                         scene_centres);
  }
  MosaicResult result;
  result.poses.assign(static_cast<std::size_t>(num_scenes), std::nullopt);
  if (options.origin_index >= 0 && options.origin_index < num_scenes) {
    result.poses[static_cast<std::size_t>(options.origin_index)] = Eigen::Matrix4f::Identity();
  }
  for (const MosaicEdge& edge : edges) {
    if (edge.registration.success && edge.src_index >= 0 && edge.src_index < num_scenes) {
      result.poses[static_cast<std::size_t>(edge.src_index)] = edge.registration.transform;
    }
  }
  for (int i = 0; i < num_scenes; ++i) {
    if (!result.poses[static_cast<std::size_t>(i)]) result.unplaced.push_back(i);
  }
  result.edges = std::move(edges);
  return result;
}

}  // namespace sgalign::testing
