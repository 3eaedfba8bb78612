// A stand-in for the SGAligner pipeline in the Redis end-to-end and fault tests: fast,
// deterministic, and steered by the object labels of the source scene, so that a test decides
// per job what a worker process does with it:
//   an object labelled "slow"         the call sleeps `slow` first (a job to kill a worker in)
//   an object labelled "unavailable"  the call fails with UNAVAILABLE (the worker retries it)
//   an object labelled "crash"        the process dies (SIGKILL) in the middle of the call
// Results: Align matches source object i to reference object i (score 1); Register succeeds
// with the identity. Both carry the pid of the process that computed them (AlignResult::match_ms,
// RegistrationResult::elapsed_ms), so a test can tell whose result was stored. A global mosaic's
// screening keeps the pairs (i, i + 1) and (i, i + 2) (loops of three that verify each edge),
// and the real pose graph combines them.
//
// Thread-safety: immutable; calls may run concurrently.
#pragma once

#include <chrono>

#include "sgalign/pipeline/pipeline.h"

namespace sgalign::testing {

class ScriptedPipeline final : public AlignmentPipeline {
 public:
  explicit ScriptedPipeline(std::chrono::milliseconds slow) : slow_(slow) {}

  StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                              const AlignOptions& options) const override;
  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions& options) const override;
  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                         const MosaicOptions& options) const override;
  StatusOr<MosaicResult> CombineMosaic(
      int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
      std::span<const Eigen::Vector3f> scene_centres) const override;

 private:
  // Applies the label script of `source`; an error for "unavailable".
  Status Act(const SceneGraph& source) const;

  std::chrono::milliseconds slow_;
};

}  // namespace sgalign::testing
