#include "service/api/alignment_api.h"

#include <google/protobuf/util/time_util.h>

#include "service/api/job_codec.h"
#include "service/api/scene_codec.h"
#include "service/store/tenant.h"
#include "sgalign/internal/task.pb.h"

namespace sgalign::service {
namespace {

using google::protobuf::util::TimeUtil;
using SteadyTime = std::chrono::steady_clock::time_point;

StatusOr<std::chrono::nanoseconds> DurationOf(const google::protobuf::Duration& d,
                                              const std::string& field) {
  if (d.seconds() < 0 || d.nanos() < 0 || d.nanos() > 999'999'999 ||
      d.seconds() > 100LL * 365 * 24 * 3600) {
    return InvalidArgument("{} must be a valid non-negative duration", field);
  }
  return std::chrono::nanoseconds(TimeUtil::DurationToNanoseconds(d));
}

}  // namespace

// An inline scene of a request, validated, waiting to be stored once the whole request passed.
struct AlignmentApi::PendingScene {
  std::string ref;
  SceneGraph scene;
};

AlignmentApi::AlignmentApi(ServiceBackend& backend, ServiceMetrics* metrics, ApiOptions options)
    : backend_(backend),
      metrics_(metrics),
      options_(std::move(options)),
      watcher_(std::make_unique<JobWatcher>(*backend.jobs, options_.watch_poll_interval)) {
  if (backend.admission == nullptr) {
    own_admission_ = NewLockedJobAdmission(*backend.jobs, *backend.queue);
  }
  admission_ = backend.admission != nullptr ? backend.admission.get() : own_admission_.get();
}

void AlignmentApi::StopAcceptingJobs() { accepting_ = false; }

namespace {
std::string FirstTaskOf(const std::string& job_id) {
  internal::Task task;
  task.set_job_id(job_id);
  task.mutable_run();
  return task.SerializeAsString();
}
}  // namespace

StatusOr<std::vector<std::string>> AlignmentApi::SweepOrphanJobs() {
  return admission_->SweepOrphans(options_.orphan_grace, FirstTaskOf);
}

StatusOr<SceneKeepAlive> AlignmentApi::KeepScenesOfUnfinishedJobsAlive() {
  return service::KeepScenesOfUnfinishedJobsAlive(
      *backend_.jobs, *backend_.scenes, [](const JobRecord& record) {
        std::vector<std::string> keys;
        v1::JobSpec spec;
        if (!spec.ParseFromString(record.request)) return keys;  // the worker fails such a job
        for (const std::string& ref : SceneRefsOfSpec(spec)) {
          keys.push_back(SceneStoreKey(record.tenant, ref));
        }
        return keys;
      });
}

AlignmentApi::~AlignmentApi() { watcher_->Stop(); }

StatusOr<v1::UploadSceneResponse> AlignmentApi::UploadScene(const std::string& tenant,
                                                            const v1::UploadSceneRequest& request) {
  if (!request.has_scene()) return InvalidArgument("scene: missing");
  SGALIGN_ASSIGN_OR_RETURN(SceneGraph scene,
                           ValidatedScene(request.scene(), options_.limits, "scene"));
  const std::string ref = SceneRefOf(scene);
  SGALIGN_ASSIGN_OR_RETURN(
      bool created, backend_.scenes->Put(SceneStoreKey(tenant, ref), EncodeStoredScene(scene)));
  if (metrics_ != nullptr) metrics_->SceneUploaded(created);
  v1::UploadSceneResponse response;
  response.set_scene_ref(ref);
  response.set_created(created);
  response.set_num_objects(static_cast<int>(scene.objects.size()));
  std::int64_t points = static_cast<std::int64_t>(scene.TotalObjectPoints());
  if (scene.scan_cloud) points += static_cast<std::int64_t>(scene.scan_cloud->points.size());
  response.set_num_points(points);
  return response;
}

StatusOr<v1::GetSceneResponse> AlignmentApi::GetScene(const std::string& tenant,
                                                      const v1::GetSceneRequest& request) {
  if (!IsWellFormedSceneRef(request.scene_ref())) {
    return InvalidArgument("scene_ref '{}' is not of the form sha256:<64 hex digits>",
                           request.scene_ref());
  }
  auto stored = backend_.scenes->Get(SceneStoreKey(tenant, request.scene_ref()));
  if (!stored.ok() && stored.status().code() == StatusCode::kNotFound) {
    return NotFound("scene '{}' not found (never uploaded, or expired)", request.scene_ref());
  }
  SGALIGN_ASSIGN_OR_RETURN(std::string bytes, std::move(stored));
  SGALIGN_ASSIGN_OR_RETURN(SceneGraph scene, DecodeStoredScene(bytes));
  v1::GetSceneResponse response;
  response.set_scene_ref(request.scene_ref());
  response.set_scene_id(scene.scene_id);
  response.set_num_objects(static_cast<int>(scene.objects.size()));
  response.set_num_relationships(static_cast<int>(scene.relationships.size()));
  std::int64_t points = static_cast<std::int64_t>(scene.TotalObjectPoints());
  if (scene.scan_cloud) points += static_cast<std::int64_t>(scene.scan_cloud->points.size());
  response.set_num_points(points);
  if (request.include_scene()) SceneToProto(scene, response.mutable_scene());
  return response;
}

Status AlignmentApi::ResolveScene(const std::string& tenant, v1::SceneInput* input,
                                  const std::string& where, std::vector<PendingScene>* pending,
                                  std::size_t* points) {
  switch (input->source_case()) {
    case v1::SceneInput::kSceneRef: {
      const std::string& ref = input->scene_ref();
      if (!IsWellFormedSceneRef(ref)) {
        return InvalidArgument("{}: scene_ref '{}' is not of the form sha256:<64 hex digits>",
                               where, ref);
      }
      SGALIGN_ASSIGN_OR_RETURN(bool known, backend_.scenes->Contains(SceneStoreKey(tenant, ref)));
      if (!known) {
        return NotFound(
            "{}: scene {} not found (never uploaded, or expired): upload it again "
            "or send it inline",
            where, ref);
      }
      return Status::Ok();
    }
    case v1::SceneInput::kScene: {
      SGALIGN_ASSIGN_OR_RETURN(SceneGraph scene,
                               ValidatedScene(input->scene(), options_.limits, where));
      *points += scene.TotalObjectPoints();
      if (scene.scan_cloud) *points += scene.scan_cloud->points.size();
      if (*points > options_.limits.max_request_points) {
        return ResourceExhausted(
            "{}: the request's inline scenes hold more than {} points; "
            "upload the scenes first and refer to them by scene_ref",
            where, options_.limits.max_request_points);
      }
      std::string ref = SceneRefOf(scene);
      input->set_scene_ref(ref);  // the stored spec refers to scenes by ref only
      pending->push_back({std::move(ref), std::move(scene)});
      return Status::Ok();
    }
    case v1::SceneInput::SOURCE_NOT_SET:
      break;
  }
  return InvalidArgument("{}: no scene given (set scene_ref or scene)", where);
}

StatusOr<v1::Job> AlignmentApi::SubmitJob(const std::string& tenant,
                                          const v1::SubmitJobRequest& request) {
  if (!accepting_.load()) {
    return Status(StatusCode::kUnavailable, "the server is shutting down; submit elsewhere");
  }
  SGALIGN_RETURN_IF_ERROR(CheckIdempotencyKey(request.idempotency_key(), options_.limits));
  SGALIGN_ASSIGN_OR_RETURN(JobKind kind, KindOfSpec(request.spec()));
  std::optional<WallTime> deadline;
  if (request.has_timeout()) {
    SGALIGN_ASSIGN_OR_RETURN(auto timeout, DurationOf(request.timeout(), "timeout"));
    if (timeout > options_.limits.max_job_timeout) {
      return InvalidArgument("timeout exceeds the limit of {} s",
                             options_.limits.max_job_timeout.count());
    }
    if (timeout.count() > 0) {
      deadline = WallClock::now() + std::chrono::duration_cast<WallClock::duration>(timeout);
    }
  }

  v1::JobSpec spec = request.spec();
  std::vector<PendingScene> pending;
  std::size_t points = 0;
  switch (kind) {
    case JobKind::kAlign:
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_align()->mutable_source(),
                                           "spec.align.source", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_align()->mutable_reference(),
                                           "spec.align.reference", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(AlignOptionsFromProto(spec.align().options()).status());
      break;
    case JobKind::kOverlap:
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_overlap()->mutable_source(),
                                           "spec.overlap.source", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_overlap()->mutable_reference(),
                                           "spec.overlap.reference", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(AlignOptionsFromProto(spec.overlap().options()).status());
      break;
    case JobKind::kRegister:
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_registration()->mutable_source(),
                                           "spec.registration.source", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_registration()->mutable_reference(),
                                           "spec.registration.reference", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(RegisterOptionsFromProto(spec.registration().options()).status());
      break;
    case JobKind::kMosaic: {
      const int n = spec.mosaic().scenes_size();
      if (n < 2) return InvalidArgument("spec.mosaic.scenes: a mosaic needs at least 2 scenes");
      if (n > options_.limits.max_mosaic_scenes) {
        return ResourceExhausted("spec.mosaic.scenes: {} scenes exceed the batch limit of {}", n,
                                 options_.limits.max_mosaic_scenes);
      }
      for (int i = 0; i < n; ++i) {
        SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_mosaic()->mutable_scenes(i),
                                             fmt::format("spec.mosaic.scenes[{}]", i), &pending,
                                             &points));
      }
      SGALIGN_RETURN_IF_ERROR(MosaicOptionsFromProto(spec.mosaic().options(), n).status());
      break;
    }
    case JobKind::kLocalize: {
      v1::LocalizeJob* job = spec.mutable_localize();
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, job->mutable_scan(), "spec.localize.scan",
                                           &pending, &points));
      switch (job->map().source_case()) {
        case v1::LocalizationMap::kScene:
          SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, job->mutable_map()->mutable_scene(),
                                               "spec.localize.map.scene", &pending, &points));
          break;
        case v1::LocalizationMap::kMosaicJobId: {
          const std::string& id = job->map().mosaic_job_id();
          SGALIGN_RETURN_IF_ERROR(CheckJobId(id).WithContext("spec.localize.map.mosaic_job_id"));
          SGALIGN_ASSIGN_OR_RETURN(JobRecord mosaic, backend_.jobs->GetOwned(id, tenant));
          SGALIGN_RETURN_IF_ERROR(
              MosaicMapSourceOf(mosaic).status().WithContext("spec.localize.map"));
          break;
        }
        case v1::LocalizationMap::SOURCE_NOT_SET:
          return InvalidArgument(
              "spec.localize.map: no map given (set scene, or mosaic_job_id of a mosaic that "
              "succeeded)");
      }
      SGALIGN_RETURN_IF_ERROR(LocalizeOptionsFromProto(job->options()).status());
      break;
    }
    case JobKind::kChanges:
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_changes()->mutable_reference(),
                                           "spec.changes.reference", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(ResolveScene(tenant, spec.mutable_changes()->mutable_rescan(),
                                           "spec.changes.rescan", &pending, &points));
      SGALIGN_RETURN_IF_ERROR(ChangeDetectionOptionsFromProto(spec.changes().options()).status());
      break;
  }

  // The request is valid: store its inline scenes, then the job, then enqueue.
  for (PendingScene& p : pending) {
    SGALIGN_ASSIGN_OR_RETURN(bool created, backend_.scenes->Put(SceneStoreKey(tenant, p.ref),
                                                                EncodeStoredScene(p.scene)));
    if (metrics_ != nullptr) metrics_->SceneUploaded(created);
  }
  JobRecord record;
  record.kind = kind;
  record.tenant = tenant;
  spec.SerializeToString(&record.request);
  record.request_digest = Sha256Hex(record.request);
  record.idempotency_key = request.idempotency_key();
  record.deadline = deadline;
  // The record and its first task in one step: never a record without a task.
  SGALIGN_ASSIGN_OR_RETURN(CreateJobResult created,
                           admission_->Admit(std::move(record), FirstTaskOf));
  if (!created.created) return JobOf(created.record);  // the idempotency key's job
  if (metrics_ != nullptr) metrics_->JobSubmitted(JobKindName(kind));
  return JobOf(created.record);
}

StatusOr<v1::Job> AlignmentApi::GetJob(const std::string& tenant,
                                       const v1::GetJobRequest& request) {
  SGALIGN_RETURN_IF_ERROR(CheckJobId(request.job_id()));
  SGALIGN_ASSIGN_OR_RETURN(JobRecord record, backend_.jobs->GetOwned(request.job_id(), tenant));
  return JobOf(record);
}

StatusOr<v1::Job> AlignmentApi::CancelJob(const std::string& tenant,
                                          const v1::CancelJobRequest& request) {
  SGALIGN_RETURN_IF_ERROR(CheckJobId(request.job_id()));
  // The owner check comes first: another tenant's job is neither cancelled nor shown.
  SGALIGN_ASSIGN_OR_RETURN(JobRecord before, backend_.jobs->GetOwned(request.job_id(), tenant));
  SGALIGN_ASSIGN_OR_RETURN(JobRecord after, backend_.jobs->Cancel(request.job_id()));
  if (!IsTerminal(before.state) && after.state == JobState::kCancelled && metrics_ != nullptr) {
    metrics_->JobCompleted(JobKindName(after.kind), JobStateName(JobState::kCancelled));
  }
  return JobOf(after);
}

StatusOr<v1::ListJobsResponse> AlignmentApi::ListJobs(const std::string& tenant,
                                                      const v1::ListJobsRequest& request) {
  JobListFilter filter;
  filter.tenant = tenant;
  if (request.state() != v1::JOB_STATE_UNSPECIFIED) {
    filter.state = JobStateFromProto(request.state());
    if (!filter.state)
      return InvalidArgument("state {} is unknown", static_cast<int>(request.state()));
  }
  if (request.kind() != v1::JOB_KIND_UNSPECIFIED) {
    filter.kind = JobKindFromProto(request.kind());
    if (!filter.kind)
      return InvalidArgument("kind {} is unknown", static_cast<int>(request.kind()));
  }
  if (request.page_size() < 0 || request.page_size() > 1000) {
    return InvalidArgument("page_size {} is out of range 0..1000", request.page_size());
  }
  filter.page_size = request.page_size() == 0 ? 50 : request.page_size();
  filter.page_token = request.page_token();
  SGALIGN_ASSIGN_OR_RETURN(JobListPage page, backend_.jobs->List(filter));
  v1::ListJobsResponse response;
  for (const JobRecord& r : page.jobs) JobRecordToProto(r, false, response.add_jobs());
  response.set_next_page_token(page.next_page_token);
  return response;
}

StatusOr<SteadyTime> AlignmentApi::WaitUntil(const v1::WaitJobRequest& request) {
  SGALIGN_RETURN_IF_ERROR(CheckJobId(request.job_id()));
  std::chrono::nanoseconds wait = options_.limits.default_wait;
  if (request.has_timeout()) {
    SGALIGN_ASSIGN_OR_RETURN(wait, DurationOf(request.timeout(), "timeout"));
  }
  wait = std::min<std::chrono::nanoseconds>(wait, options_.limits.max_wait);
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(wait);
}

Status AlignmentApi::CheckJobAccess(const std::string& tenant, const std::string& job_id) {
  SGALIGN_RETURN_IF_ERROR(CheckJobId(job_id));
  return backend_.jobs->GetOwned(job_id, tenant).status();
}

StatusOr<v1::Job> AlignmentApi::WaitJobBlocking(const std::string& tenant,
                                                const v1::WaitJobRequest& request,
                                                std::optional<SteadyTime> call_deadline) {
  SGALIGN_ASSIGN_OR_RETURN(SteadyTime until, WaitUntil(request));
  SGALIGN_RETURN_IF_ERROR(CheckJobAccess(tenant, request.job_id()));
  const bool call_ends_first = call_deadline && *call_deadline < until;
  if (call_ends_first) until = *call_deadline;
  SGALIGN_ASSIGN_OR_RETURN(JobRecord record, watcher_->WaitBlocking(request.job_id(), until));
  if (call_ends_first && !IsTerminal(record.state)) {
    return Status(StatusCode::kDeadlineExceeded, "the call's deadline passed while waiting");
  }
  return JobOf(record);
}

StatusOr<v1::Job> AlignmentApi::SubmitForCall(const std::string& tenant, v1::JobSpec spec,
                                              std::optional<SteadyTime> call_deadline) {
  v1::SubmitJobRequest request;
  *request.mutable_spec() = std::move(spec);
  auto remaining =
      std::chrono::duration_cast<std::chrono::nanoseconds>(options_.limits.default_sync_timeout);
  if (call_deadline) {
    remaining = std::chrono::duration_cast<std::chrono::nanoseconds>(
        *call_deadline - std::chrono::steady_clock::now());
    if (remaining.count() <= 0) {
      return Status(StatusCode::kDeadlineExceeded, "the call's deadline passed before submit");
    }
    // The call decides the job's end: at its deadline it abandons (cancels) the job. The job's
    // own clock runs a grace longer, so that the two do not race (a job that outlives a front
    // end that died still ends by itself).
    constexpr std::chrono::nanoseconds kAbandonGrace = std::chrono::seconds(2);
    remaining = std::min<std::chrono::nanoseconds>(remaining + kAbandonGrace,
                                                   options_.limits.max_job_timeout);
  }
  *request.mutable_timeout() = TimeUtil::NanosecondsToDuration(remaining.count());
  return SubmitJob(tenant, request);
}

StatusOr<v1::JobResult> AlignmentApi::CallOutcome(const JobRecord& record) {
  switch (record.state) {
    case JobState::kSucceeded: {
      v1::JobResult result;
      if (!result.ParseFromString(record.result)) {
        return DataLoss("the stored result of job {} is corrupt", record.job_id);
      }
      return result;
    }
    case JobState::kFailed:
    case JobState::kCancelled:
      if (!record.error.ok()) return record.error.WithContext("job " + record.job_id);
      return Status(StatusCode::kCancelled, "job " + record.job_id + " was cancelled");
    case JobState::kQueued:
    case JobState::kRunning:
      break;
  }
  return Status(StatusCode::kDeadlineExceeded,
                fmt::format("job {} did not finish within the call's deadline", record.job_id));
}

StatusOr<v1::JobResult> AlignmentApi::CallBlocking(const std::string& tenant, v1::JobSpec spec,
                                                   std::optional<SteadyTime> call_deadline) {
  SGALIGN_ASSIGN_OR_RETURN(v1::Job job, SubmitForCall(tenant, std::move(spec), call_deadline));
  const SteadyTime until = call_deadline.value_or(std::chrono::steady_clock::now() +
                                                  options_.limits.default_sync_timeout);
  SGALIGN_ASSIGN_OR_RETURN(JobRecord record, watcher_->WaitBlocking(job.job_id(), until));
  if (!IsTerminal(record.state)) AbandonJob(tenant, record.job_id);
  return CallOutcome(record);
}

void AlignmentApi::AbandonJob(const std::string& tenant, const std::string& job_id) {
  v1::CancelJobRequest cancel;
  cancel.set_job_id(job_id);
  (void)CancelJob(tenant, cancel);
}

v1::Job AlignmentApi::JobOf(const JobRecord& record) {
  v1::Job job;
  JobRecordToProto(record, true, &job);
  return job;
}

Status AlignmentApi::CheckBackend() {
  SGALIGN_RETURN_IF_ERROR(backend_.queue->Stats().status());
  SGALIGN_RETURN_IF_ERROR(backend_.scenes->Stats().status());
  return backend_.jobs->Count().status();
}

}  // namespace sgalign::service
