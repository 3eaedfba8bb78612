#include "service/grpc/grpc_service.h"

#include <atomic>
#include <mutex>

#include "service/api/job_codec.h"

namespace sgalign::service {
namespace {

using SteadyTime = std::chrono::steady_clock::time_point;

std::string_view GrpcCodeName(grpc::StatusCode code) {
  return StatusCodeName(static_cast<StatusCode>(code));
}

// The call's deadline on the steady clock; nullopt when it has none.
std::optional<SteadyTime> CallDeadline(const grpc::CallbackServerContext* context) {
  const auto deadline = context->deadline();
  const auto now = std::chrono::system_clock::now();
  if (deadline - now > std::chrono::hours(24 * 365)) return std::nullopt;  // infinite
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(deadline - now);
}

// Counts one request when it finishes.
class RequestCounter {
 public:
  RequestCounter(ServiceMetrics* metrics, const char* rpc)
      : metrics_(metrics), rpc_(rpc), start_(std::chrono::steady_clock::now()) {}
  void Done(grpc::StatusCode code) const {
    if (metrics_ == nullptr) return;
    metrics_->Request(
        rpc_, GrpcCodeName(code),
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }

 private:
  ServiceMetrics* metrics_;
  const char* rpc_;
  SteadyTime start_;
};

// A unary call answered when a watched job changes: WaitJob and the synchronous calls.
// Lifetime: gRPC owns it from the handler's return until OnDone(), which deletes it.
class WatchReactor final : public grpc::ServerUnaryReactor {
 public:
  // Called with the record when it is terminal, or (timed_out) when `until` passed first.
  using Answer = std::function<grpc::Status(const JobRecord& record, bool timed_out)>;

  WatchReactor(JobWatcher& watcher, RequestCounter counter, Answer answer,
               std::function<void()> on_abandon)
      : watcher_(watcher),
        counter_(counter),
        answer_(std::move(answer)),
        on_abandon_(std::move(on_abandon)) {}

  void Begin(const std::string& job_id, SteadyTime until) {
    std::lock_guard lock(mu_);
    watch_id_ = watcher_.Watch(job_id, 0, until,
                               [this](JobWatcher::Event event, const StatusOr<JobRecord>& record) {
                                 return OnEvent(event, record);
                               });
  }

  void OnCancel() override {
    if (TryFinish(grpc::Status(grpc::StatusCode::CANCELLED, "the call was cancelled")) &&
        on_abandon_) {
      on_abandon_();
    }
  }

  void OnDone() override {
    std::uint64_t id = 0;
    {
      std::lock_guard lock(mu_);
      id = watch_id_;
    }
    if (id != 0) watcher_.Unwatch(id);  // a stream refused before Begin() has no watch
    delete this;
  }

 private:
  bool OnEvent(JobWatcher::Event event, const StatusOr<JobRecord>& record) {
    if (event == JobWatcher::Event::kError) {
      TryFinish(ToGrpcStatus(record.status()));
      return false;
    }
    if (event == JobWatcher::Event::kChanged && !IsTerminal(record->state)) return true;
    const grpc::Status status = answer_(*record, event == JobWatcher::Event::kTimedOut);
    TryFinish(status);  // `this` may be gone from here on
    return false;
  }

  bool TryFinish(const grpc::Status& status) {
    bool expected = false;
    if (!finished_.compare_exchange_strong(expected, true)) return false;
    counter_.Done(status.error_code());
    Finish(status);
    return true;
  }

  JobWatcher& watcher_;
  const RequestCounter counter_;
  const Answer answer_;
  const std::function<void()> on_abandon_;
  std::atomic<bool> finished_{false};
  std::mutex mu_;
  std::uint64_t watch_id_ = 0;  // guarded by mu_
};

// StreamJobProgress: a Job snapshot now and on every change, the terminal one last.
class ProgressStreamReactor final : public grpc::ServerWriteReactor<v1::Job> {
 public:
  ProgressStreamReactor(JobWatcher& watcher, RequestCounter counter)
      : watcher_(watcher), counter_(counter) {}

  void Begin(const std::string& job_id) {
    std::lock_guard lock(mu_);
    watch_id_ =
        watcher_.Watch(job_id, 0, std::chrono::steady_clock::now() + std::chrono::hours(24 * 30),
                       [this](JobWatcher::Event event, const StatusOr<JobRecord>& record) {
                         return OnEvent(event, record);
                       });
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mu_);
    writing_ = false;
    if (!ok) {
      FinishLocked(grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
      return;
    }
    WriteNextLocked();
  }

  void OnCancel() override {
    std::lock_guard lock(mu_);
    FinishLocked(grpc::Status(grpc::StatusCode::CANCELLED, "the call was cancelled"));
  }

  void OnDone() override {
    std::uint64_t id = 0;
    {
      std::lock_guard lock(mu_);
      id = watch_id_;
    }
    if (id != 0) watcher_.Unwatch(id);  // a stream refused before Begin() has no watch
    delete this;
  }

 private:
  bool OnEvent(JobWatcher::Event event, const StatusOr<JobRecord>& record) {
    std::lock_guard lock(mu_);
    if (finished_) return false;
    if (event == JobWatcher::Event::kError) {
      FinishLocked(ToGrpcStatus(record.status()));
      return false;
    }
    if (event == JobWatcher::Event::kTimedOut) {
      FinishLocked(grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "stream open too long"));
      return false;
    }
    pending_ = AlignmentApi::JobOf(*record);
    has_pending_ = true;
    const bool terminal = IsTerminal(record->state);
    if (terminal) last_queued_ = true;
    WriteNextLocked();
    return !terminal;
  }

  // Writes the newest snapshot if no write is in flight; finishes after the terminal one.
  void WriteNextLocked() {
    if (finished_ || writing_) return;
    if (has_pending_) {
      current_ = std::move(pending_);
      has_pending_ = false;
      writing_ = true;
      StartWrite(&current_);
      return;
    }
    if (last_queued_) FinishLocked(grpc::Status::OK);
  }

  void FinishLocked(const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    counter_.Done(status.error_code());
    Finish(status);
  }

  JobWatcher& watcher_;
  const RequestCounter counter_;
  std::mutex mu_;
  std::uint64_t watch_id_ = 0;  // guarded by mu_
  v1::Job current_;             // being written; guarded by mu_
  v1::Job pending_;             // newest snapshot not yet written; guarded by mu_
  bool has_pending_ = false;    // guarded by mu_
  bool writing_ = false;        // guarded by mu_
  bool last_queued_ = false;    // the terminal snapshot was taken; guarded by mu_
  bool finished_ = false;       // guarded by mu_
};

}  // namespace

grpc::Status ToGrpcStatus(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return {static_cast<grpc::StatusCode>(status.code()), status.message()};
}

SceneAlignmentGrpcService::SceneAlignmentGrpcService(AlignmentApi& api,
                                                     const TokenAuthenticator& auth,
                                                     ServiceMetrics* metrics)
    : api_(api), auth_(auth), metrics_(metrics) {}

StatusOr<std::string> SceneAlignmentGrpcService::Authenticate(
    grpc::CallbackServerContext* context) const {
  if (!auth_.enabled()) return auth_.Check("");
  const auto& metadata = context->client_metadata();
  if (metadata.count("authorization") > 1) {
    return Status(StatusCode::kUnauthenticated, "more than one authorization value");
  }
  auto it = metadata.find("authorization");
  if (it == metadata.end()) return auth_.Check("");
  return auth_.Check(std::string_view(it->second.data(), it->second.size()));
}

template <typename Response, typename Call>
grpc::ServerUnaryReactor* SceneAlignmentGrpcService::Unary(const char* rpc,
                                                           grpc::CallbackServerContext* context,
                                                           Response* response, Call call) {
  const RequestCounter counter(metrics_, rpc);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  StatusOr<std::string> tenant = Authenticate(context);
  grpc::Status status;
  if (!tenant.ok()) {
    status = ToGrpcStatus(tenant.status());
  } else {
    try {
      auto result = call(*tenant);
      if (result.ok()) {
        *response = std::move(result).value();
      } else {
        status = ToGrpcStatus(result.status());
      }
    } catch (const std::exception& e) {  // no exception may end the process
      status = grpc::Status(grpc::StatusCode::INTERNAL,
                            std::string("the request could not be handled: ") + e.what());
    } catch (...) {
      status = grpc::Status(grpc::StatusCode::INTERNAL, "the request could not be handled");
    }
  }
  counter.Done(status.error_code());
  reactor->Finish(status);
  return reactor;
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::UploadScene(
    grpc::CallbackServerContext* context, const v1::UploadSceneRequest* request,
    v1::UploadSceneResponse* response) {
  return Unary("UploadScene", context, response,
               [&](const std::string& t) { return api_.UploadScene(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::GetScene(grpc::CallbackServerContext* context,
                                                              const v1::GetSceneRequest* request,
                                                              v1::GetSceneResponse* response) {
  return Unary("GetScene", context, response,
               [&](const std::string& t) { return api_.GetScene(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::SubmitJob(grpc::CallbackServerContext* context,
                                                               const v1::SubmitJobRequest* request,
                                                               v1::Job* response) {
  return Unary("SubmitJob", context, response,
               [&](const std::string& t) { return api_.SubmitJob(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::GetJob(grpc::CallbackServerContext* context,
                                                            const v1::GetJobRequest* request,
                                                            v1::Job* response) {
  return Unary("GetJob", context, response,
               [&](const std::string& t) { return api_.GetJob(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::CancelJob(grpc::CallbackServerContext* context,
                                                               const v1::CancelJobRequest* request,
                                                               v1::Job* response) {
  return Unary("CancelJob", context, response,
               [&](const std::string& t) { return api_.CancelJob(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::ListJobs(grpc::CallbackServerContext* context,
                                                              const v1::ListJobsRequest* request,
                                                              v1::ListJobsResponse* response) {
  return Unary("ListJobs", context, response,
               [&](const std::string& t) { return api_.ListJobs(t, *request); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::WaitJob(grpc::CallbackServerContext* context,
                                                             const v1::WaitJobRequest* request,
                                                             v1::Job* response) {
  const RequestCounter counter(metrics_, "WaitJob");
  const StatusOr<std::string> tenant = Authenticate(context);
  StatusOr<SteadyTime> until = tenant.ok() ? api_.WaitUntil(*request) : tenant.status();
  if (until.ok()) {
    const Status access = api_.CheckJobAccess(*tenant, request->job_id());
    if (!access.ok()) until = access;
  }
  if (!until.ok()) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    const grpc::Status status = ToGrpcStatus(until.status());
    counter.Done(status.error_code());
    reactor->Finish(status);
    return reactor;
  }
  auto* reactor = new WatchReactor(
      api_.watcher(), counter,
      [response](const JobRecord& record, bool /*timed_out*/) {
        *response = AlignmentApi::JobOf(record);  // a timed-out wait returns the job as it is
        return grpc::Status::OK;
      },
      nullptr);
  reactor->Begin(request->job_id(), *until);
  return reactor;
}

grpc::ServerWriteReactor<v1::Job>* SceneAlignmentGrpcService::StreamJobProgress(
    grpc::CallbackServerContext* context, const v1::StreamJobProgressRequest* request) {
  const RequestCounter counter(metrics_, "StreamJobProgress");
  auto* reactor = new ProgressStreamReactor(api_.watcher(), counter);
  const StatusOr<std::string> tenant = Authenticate(context);
  Status ok = tenant.status();
  if (ok.ok()) ok = api_.CheckJobAccess(*tenant, request->job_id());
  if (!ok.ok()) {
    // Finishing from the handler is allowed; OnDone() still runs and deletes the reactor.
    const grpc::Status status = ToGrpcStatus(ok);
    counter.Done(status.error_code());
    reactor->Finish(status);
    return reactor;
  }
  reactor->Begin(request->job_id());
  return reactor;
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::SyncCall(
    const char* rpc, grpc::CallbackServerContext* context, v1::JobSpec spec,
    std::function<void(v1::JobResult&)> deliver) {
  const RequestCounter counter(metrics_, rpc);
  const std::optional<SteadyTime> deadline = CallDeadline(context);
  const StatusOr<std::string> tenant = Authenticate(context);
  StatusOr<v1::Job> job = tenant.ok() ? api_.SubmitForCall(*tenant, std::move(spec), deadline)
                                      : StatusOr<v1::Job>(tenant.status());
  if (!job.ok()) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    const grpc::Status status = ToGrpcStatus(job.status());
    counter.Done(status.error_code());
    reactor->Finish(status);
    return reactor;
  }
  const std::string job_id = job->job_id();
  AlignmentApi* api = &api_;
  auto* reactor = new WatchReactor(
      api_.watcher(), counter,
      [api, job_id, tenant = *tenant, deliver = std::move(deliver)](const JobRecord& record,
                                                                    bool timed_out) {
        if (timed_out) {
          api->AbandonJob(tenant, job_id);
          return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                              "job " + job_id + " did not finish within the call's deadline");
        }
        auto result = AlignmentApi::CallOutcome(record);
        if (!result.ok()) return ToGrpcStatus(result.status());
        deliver(*result);
        return grpc::Status::OK;
      },
      [api, job_id, tenant = *tenant] { api->AbandonJob(tenant, job_id); });
  reactor->Begin(job_id, deadline.value_or(std::chrono::steady_clock::now() +
                                           api_.limits().default_sync_timeout));
  return reactor;
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::Align(grpc::CallbackServerContext* context,
                                                           const v1::AlignJob* request,
                                                           v1::AlignResult* response) {
  v1::JobSpec spec;
  *spec.mutable_align() = *request;
  return SyncCall("Align", context, std::move(spec),
                  [response](v1::JobResult& r) { *response = std::move(*r.mutable_align()); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::CheckOverlap(
    grpc::CallbackServerContext* context, const v1::OverlapJob* request,
    v1::OverlapResult* response) {
  v1::JobSpec spec;
  *spec.mutable_overlap() = *request;
  return SyncCall("CheckOverlap", context, std::move(spec),
                  [response](v1::JobResult& r) { *response = std::move(*r.mutable_overlap()); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::Register(grpc::CallbackServerContext* context,
                                                              const v1::RegisterJob* request,
                                                              v1::RegistrationResult* response) {
  v1::JobSpec spec;
  *spec.mutable_registration() = *request;
  return SyncCall("Register", context, std::move(spec), [response](v1::JobResult& r) {
    *response = std::move(*r.mutable_registration());
  });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::Localize(grpc::CallbackServerContext* context,
                                                              const v1::LocalizeJob* request,
                                                              v1::LocalizeResult* response) {
  v1::JobSpec spec;
  *spec.mutable_localize() = *request;
  return SyncCall("Localize", context, std::move(spec),
                  [response](v1::JobResult& r) { *response = std::move(*r.mutable_localize()); });
}

grpc::ServerUnaryReactor* SceneAlignmentGrpcService::DetectChanges(
    grpc::CallbackServerContext* context, const v1::ChangesJob* request,
    v1::ChangesResult* response) {
  v1::JobSpec spec;
  *spec.mutable_changes() = *request;
  return SyncCall("DetectChanges", context, std::move(spec),
                  [response](v1::JobResult& r) { *response = std::move(*r.mutable_changes()); });
}

}  // namespace sgalign::service
