// A deterministic test double of AlignmentPipeline, for the service's plumbing tests only (never
// used by a server binary): objects match when their labels are equal; registration is the
// translation between the centroids of matched objects. Mosaics: the screening embeds each
// object as a one-hot vector of its label and runs the real pair screening (pair_screening.h);
// a global mosaic is combined by the real pose graph (CombineGlobal), a TO_ORIGIN one places
// every scene whose edge to the origin succeeded. It can hold calls at a gate (to test full queues,
// cancellation and deadlines) and fail on request.
//
// Thread-safety: all methods are thread-safe.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>

#include "sgalign/pipeline/pipeline.h"

namespace sgalign::service::testing {

class LabelMatchingPipeline final : public AlignmentPipeline {
 public:
  StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                              const AlignOptions& options) const override;
  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions& options) const override;
  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                         const MosaicOptions& options) const override;
  StatusOr<MosaicResult> CombineMosaic(
      int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
      std::span<const Eigen::Vector3f> scene_centres) const override;

  // While closed, every call waits at the gate (counted in waiting()) until Open().
  void Close();
  void Open();
  int waiting() const;
  // The next `n` calls fail with `status` (after passing the gate).
  void FailNext(int n, Status status);
  // The next `n` calls throw std::runtime_error(`what`) (after passing the gate).
  void ThrowNext(int n, std::string what);
  // The next `n` calls wait (counted in waiting()) until Open(); later calls pass.
  void HoldNext(int n);
  int calls() const { return calls_.load(); }

 private:
  Status Enter() const;

  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  bool closed_ = false;           // guarded by mu_
  mutable int waiting_ = 0;       // guarded by mu_
  mutable int fail_left_ = 0;     // guarded by mu_
  Status fail_status_;            // guarded by mu_
  mutable int throw_left_ = 0;    // guarded by mu_
  std::string throw_what_;        // guarded by mu_
  mutable int hold_left_ = 0;     // guarded by mu_
  std::uint64_t open_count_ = 0;  // Open() calls; guarded by mu_
  mutable std::atomic<int> calls_{0};
};

}  // namespace sgalign::service::testing
