// ServiceMetrics: the one place that defines every Prometheus metric of the service (front end
// and workers). Names follow Prometheus conventions: prefix sgalign_, counters end in _total,
// durations are histograms in _seconds.
//
//   sgalign_jobs_submitted_total{kind}                   jobs accepted by the front end
//   sgalign_jobs_completed_total{kind,outcome}           outcome = succeeded|failed|cancelled
//   sgalign_job_queue_wait_seconds{kind}                 enqueue -> a worker took it (per task)
//   sgalign_job_run_seconds{kind}                        worker run time (per task)
//   sgalign_tasks_retried_total{kind}                    tasks handed back for a retry
//   sgalign_tasks_dead_lettered_total{kind}
//   sgalign_jobs_in_flight                               tasks running on this process's workers
//   sgalign_workers                                      worker slots of this process
//   sgalign_queue_depth / sgalign_queue_in_flight / sgalign_queue_dead_letters  (sampled)
//   sgalign_scene_store_scenes / sgalign_scene_store_bytes                       (sampled)
//   sgalign_requests_total{rpc,code}                     gRPC and REST requests, code = gRPC name
//   sgalign_request_duration_seconds{rpc}
//   sgalign_embedding_cache_hits_total / _misses_total    the pipeline's per-scene feature cache
//   sgalign_embedding_cache_entries
//   sgalign_scene_cache_hits_total / _misses_total        the worker's decoded-scene cache
//   sgalign_scenes_uploaded_total{created}
//   sgalign_registrations_total{seed,outcome}           where each worker registration's
//                                                        transform came from
//                                                        (RegistrationSeedName); outcome =
//                                                        success|failed
//   sgalign_mosaic_pairs_total{stage}                   global mosaics' pairs: screened (all
//                                                        N(N-1)/2 scored), candidate (registered),
//                                                        kept / rejected by the pose graph, failed
//                                                        (registration failed)
//   sgalign_changes_objects_total{class}                objects classified by changes jobs:
//                                                        unchanged, moved, removed, added,
//                                                        relabelled
//   sgalign_localizations_total{outcome,map}            localize jobs: registered, map_refined,
//                                                        not_localized; map scene or mosaic
//
// Task kinds in the per-task metrics: align, overlap, register, localize, changes, mosaic_plan,
// mosaic_pair, mosaic_combine. Job kinds: align, overlap, register, mosaic, localize, changes.
//
// Thread-safety: all methods are thread-safe (prometheus-cpp metrics are atomic; the families
// are created once in the constructor). Ownership: the registry must outlive this object.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <prometheus/registry.h>

#include "service/queue/job_queue.h"
#include "service/store/scene_store.h"

namespace sgalign::service {

class ServiceMetrics {
 public:
  explicit ServiceMetrics(prometheus::Registry& registry);
  ~ServiceMetrics();
  ServiceMetrics(const ServiceMetrics&) = delete;
  ServiceMetrics& operator=(const ServiceMetrics&) = delete;

  void JobSubmitted(std::string_view kind);
  void JobCompleted(std::string_view kind, std::string_view outcome);
  void TaskStarted(std::string_view task_kind, double queue_wait_seconds);
  void TaskFinished(std::string_view task_kind, double run_seconds);
  void TaskRetried(std::string_view task_kind);
  void TaskDeadLettered(std::string_view task_kind);
  void AddWorkers(int delta);
  void Request(std::string_view rpc, std::string_view code, double seconds);
  void SceneCache(bool hit);
  // The pipeline's cumulative cache counters (AlignmentPipeline::cache_stats()); the counters
  // advance by the growth since the previous call.
  void SampleEmbeddingCache(std::uint64_t hits, std::uint64_t misses, std::size_t entries);
  void SceneUploaded(bool created);
  // One registration finished by a worker (a register job or a mosaic pair).
  void Registration(std::string_view seed, bool success);
  // Pairs of a global mosaic at one stage: "screened", "candidate", "kept", "rejected", "failed".
  void MosaicPairs(std::string_view stage, std::int64_t count);
  // Objects of a finished changes job in one class (ChangeClassName: "unchanged", "moved", ...).
  void ChangesObjects(std::string_view change_class, std::int64_t count);
  // A finished localize job: outcome "registered", "map_refined" or "not_localized"; map
  // "scene" or "mosaic".
  void Localization(std::string_view outcome, std::string_view map);

  // Sampled gauges: SampleBackend() asks the queue and the scene store (either may be null) for
  // their sizes; the /metrics handler calls it before serialising. The sources are borrowed
  // and must outlive this object or be reset with SetBackendSources(nullptr, nullptr).
  void SetBackendSources(JobQueue* queue, SceneStore* scenes);
  void SampleBackend();

 private:
  struct Families;
  std::unique_ptr<Families> f_;
};

}  // namespace sgalign::service
