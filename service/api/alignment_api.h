// AlignmentApi: the handlers behind every RPC of sgalign.v1.SceneAlignment, independent of the
// transport. The gRPC service (service/grpc/) and the REST facade (service/rest/) are thin
// adapters over this class, so both validate, store and enqueue in exactly the same way.
//
// Every method validates its request completely before it changes anything (nothing is stored
// for a request that fails), and returns a Status whose code the adapters pass on unchanged:
// INVALID_ARGUMENT / RESOURCE_EXHAUSTED / NOT_FOUND / ALREADY_EXISTS / UNAVAILABLE.
//
// Thread-safety: all methods are thread-safe. Ownership: the backend and the metrics (may be
// null) are borrowed and must outlive the API.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "service/api/job_watcher.h"
#include "service/api/request_validation.h"
#include "service/backend.h"
#include "service/job_record.h"
#include "service/metrics/service_metrics.h"
#include "service/store/scene_keepalive.h"
#include "sgalign/core/status.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::service {

struct ApiOptions {
  RequestLimits limits;
  std::chrono::milliseconds watch_poll_interval{50};  // how often waiters look at their jobs
  // The orphan sweep (JobAdmission::SweepOrphans): a QUEUED record this old without a task is
  // given a new one. AlignmentServer sweeps every orphan_sweep_interval (0: never).
  std::chrono::milliseconds orphan_grace{60'000};
  std::chrono::milliseconds orphan_sweep_interval{30'000};
};

class AlignmentApi {
 public:
  AlignmentApi(ServiceBackend& backend, ServiceMetrics* metrics, ApiOptions options);
  ~AlignmentApi();
  AlignmentApi(const AlignmentApi&) = delete;
  AlignmentApi& operator=(const AlignmentApi&) = delete;

  // Every request is made for a tenant (the tenant of its token, TokenAuthenticator::Check):
  // what it creates belongs to that tenant, and what it reads must (store/tenant.h). A job or
  // scene of another tenant is NOT_FOUND, with the message an unknown id gets.
  StatusOr<v1::UploadSceneResponse> UploadScene(const std::string& tenant,
                                                const v1::UploadSceneRequest& request);
  StatusOr<v1::GetSceneResponse> GetScene(const std::string& tenant,
                                          const v1::GetSceneRequest& request);
  StatusOr<v1::Job> SubmitJob(const std::string& tenant, const v1::SubmitJobRequest& request);
  StatusOr<v1::Job> GetJob(const std::string& tenant, const v1::GetJobRequest& request);
  StatusOr<v1::Job> CancelJob(const std::string& tenant, const v1::CancelJobRequest& request);
  StatusOr<v1::ListJobsResponse> ListJobs(const std::string& tenant,
                                          const v1::ListJobsRequest& request);

  // OK when `job_id` is well formed and names a job of `tenant`; NOT_FOUND otherwise. The
  // watching transports (WaitJob, StreamJobProgress) ask before they watch.
  Status CheckJobAccess(const std::string& tenant, const std::string& job_id);

  // WaitJob: when the wait of `request` ends (its timeout, the default, capped).
  StatusOr<std::chrono::steady_clock::time_point> WaitUntil(const v1::WaitJobRequest& request);
  // Blocking WaitJob for thread-per-request transports (REST); `call_deadline` ends it with
  // DEADLINE_EXCEEDED.
  StatusOr<v1::Job> WaitJobBlocking(
      const std::string& tenant, const v1::WaitJobRequest& request,
      std::optional<std::chrono::steady_clock::time_point> call_deadline);

  // Synchronous calls: submits `spec` as a job whose own deadline is the call's (the default
  // sync timeout when the call has none). Returns the job as submitted.
  StatusOr<v1::Job> SubmitForCall(
      const std::string& tenant, v1::JobSpec spec,
      std::optional<std::chrono::steady_clock::time_point> call_deadline);
  // The terminal record's result, or its error as the call's status.
  static StatusOr<v1::JobResult> CallOutcome(const JobRecord& record);
  // Blocking synchronous call (REST): SubmitForCall + wait + CallOutcome; the job is cancelled
  // when the deadline passes first.
  StatusOr<v1::JobResult> CallBlocking(
      const std::string& tenant, v1::JobSpec spec,
      std::optional<std::chrono::steady_clock::time_point> call_deadline);
  // Cancels a job that the caller gave up on (sync call ended); errors are ignored.
  void AbandonJob(const std::string& tenant, const std::string& job_id);

  // The API view of a record (with its result when succeeded).
  static v1::Job JobOf(const JobRecord& record);

  // OK when the backend answers (readiness).
  Status CheckBackend();

  // From now on every submit (SubmitJob, the synchronous calls) is UNAVAILABLE; everything else
  // is served as before. Shutdown calls it before the workers stop, so no job is accepted that
  // no worker would run. Irreversible.
  void StopAcceptingJobs();

  // One pass of the orphan sweep (see ApiOptions): the ids of the jobs given a new first task.
  StatusOr<std::vector<std::string>> SweepOrphanJobs();

  // One pass restarting the TTL of every scene a QUEUED or RUNNING job references
  // (service/store/scene_keepalive.h); the sweeper runs it with the orphan sweep.
  StatusOr<SceneKeepAlive> KeepScenesOfUnfinishedJobsAlive();

  JobWatcher& watcher() { return *watcher_; }
  const RequestLimits& limits() const { return options_.limits; }

 private:
  struct PendingScene;
  Status ResolveScene(const std::string& tenant, v1::SceneInput* input, const std::string& where,
                      std::vector<PendingScene>* pending, std::size_t* points);

  ServiceBackend& backend_;
  ServiceMetrics* const metrics_;
  const ApiOptions options_;
  std::unique_ptr<JobWatcher> watcher_;
  std::unique_ptr<JobAdmission> own_admission_;  // when the backend brings none
  JobAdmission* admission_ = nullptr;
  std::atomic<bool> accepting_{true};
};

}  // namespace sgalign::service
