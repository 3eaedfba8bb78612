#include "service/worker/worker_loop.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <list>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "service/api/job_codec.h"
#include "service/api/scene_codec.h"
#include "service/store/tenant.h"
#include "service/worker/scene_cache.h"
#include "sgalign/internal/task.pb.h"
#include "sgalign/pipeline/feature_cache.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::service {
namespace {

using Clock = std::chrono::steady_clock;

std::string DefaultWorkerId() {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  return fmt::format("{}-{}", host[0] != '\0' ? host : "worker", getpid());
}

double SecondsSince(WallTime t) {
  const double s = std::chrono::duration<double>(WallClock::now() - t).count();
  return std::max(0.0, s);
}

// A pipeline error that is about the machine, not the request.
bool IsPipelineRetryable(const Status& s) {
  return s.code() == StatusCode::kUnavailable || s.code() == StatusCode::kResourceExhausted ||
         s.code() == StatusCode::kAborted;
}

const char* TaskKindName(const internal::Task& task, JobKind kind) {
  switch (task.step_case()) {
    case internal::Task::kPair:
      return "mosaic_pair";
    case internal::Task::kCombine:
      return "mosaic_combine";
    case internal::Task::kRun:
    case internal::Task::STEP_NOT_SET:
      break;
  }
  switch (kind) {
    case JobKind::kAlign:
      return "align";
    case JobKind::kOverlap:
      return "overlap";
    case JobKind::kRegister:
      return "register";
    case JobKind::kMosaic:
      return "mosaic_plan";
    case JobKind::kLocalize:
      return "localize";
    case JobKind::kChanges:
      return "changes";
  }
  return "unknown";
}

// Why the result of a running pipeline call must be discarded. kOverrun: the monitor ended the
// task (its job failed, its message acked) because it ran past a deadline.
enum class Interrupt : int { kNone = 0, kCancelled = 1, kOverrun = 2, kHandedBack = 3 };

// One task being processed; shared between its task thread and the monitor.
struct RunningTask {
  QueueMessage message;
  std::atomic<int> interrupt{0};
  std::atomic<bool> replaced{false};  // the monitor started a thread to take over its slot
  Clock::time_point last_touch = Clock::now();  // monitor thread only

  // Set by the task thread once its job is known, read by the monitor.
  std::mutex mu;
  std::optional<WallTime> deadline;           // the job's own; guarded by mu
  std::optional<Clock::time_point> limit_at;  // the server's runtime limit; guarded by mu
  std::chrono::milliseconds limit{0};         // guarded by mu
  std::string task_kind;                      // guarded by mu
  std::optional<JobKind> job_kind;            // guarded by mu
};

// What processing a task came to. kOverrun: the monitor settled it already.
struct TaskEnd {
  enum Kind { kAck, kRetry, kHandBack, kDeadLetter, kOverrun } kind = kAck;
  Status reason;  // kRetry / kDeadLetter
};

TaskEnd Ack() { return {}; }
TaskEnd Retry(Status s) { return {TaskEnd::kRetry, std::move(s)}; }

}  // namespace

class WorkerLoop::Impl {
 public:
  Impl(ServiceBackend& backend, const AlignmentPipeline& pipeline, ServiceMetrics* metrics,
       WorkerOptions options)
      : backend_(backend),
        pipeline_(pipeline),
        metrics_(metrics),
        options_(std::move(options)),
        cache_(options_.scene_cache_entries, options_.scene_cache_points) {
    if (options_.worker_id.empty()) options_.worker_id = DefaultWorkerId();
    if (options_.parallel_tasks <= 0) {
      options_.parallel_tasks = std::max(1U, std::thread::hardware_concurrency());
    }
  }

  Status Start() {
    std::lock_guard lock(control_mu_);
    if (started_) return FailedPrecondition("worker {} already started", options_.worker_id);
    started_ = true;
    stopping_ = false;
    {
      std::lock_guard run_lock(mu_);
      for (int i = 0; i < options_.parallel_tasks; ++i)
        threads_.emplace_back([this] { TaskThread(); });
    }
    monitor_ = std::thread([this] { MonitorThread(); });
    if (metrics_ != nullptr) metrics_->AddWorkers(options_.parallel_tasks);
    spdlog::info("worker {}: {} task slots", options_.worker_id, options_.parallel_tasks);
    return Status::Ok();
  }

  void Stop() {
    std::lock_guard lock(control_mu_);
    if (!started_) return;
    stopping_ = true;
    {
      std::unique_lock run_lock(mu_);
      const bool drained =
          idle_cv_.wait_for(run_lock, options_.drain_timeout, [this] { return running_.empty(); });
      if (!drained) {
        for (auto& [id, task] : running_) HandBack(*task);
      }
    }
    // The monitor may add replacement threads until it sees stopping_: join until none is left.
    for (;;) {
      std::list<std::thread> threads;
      {
        std::lock_guard run_lock(mu_);
        threads.swap(threads_);
      }
      if (threads.empty()) break;
      for (std::thread& t : threads) t.join();
    }
    {
      std::lock_guard run_lock(mu_);
      monitor_stop_ = true;
    }
    monitor_cv_.notify_all();
    monitor_.join();
    if (metrics_ != nullptr) metrics_->AddWorkers(-options_.parallel_tasks);
    started_ = false;
    spdlog::info("worker {}: stopped after {} tasks", options_.worker_id, tasks_done_.load());
  }

  const std::string& worker_id() const { return options_.worker_id; }
  std::int64_t tasks_done() const { return tasks_done_.load(); }
  std::int64_t tasks_overrun() const { return tasks_overrun_.load(); }

 private:
  void TaskThread() {
    while (!stopping_) {
      try {
        auto next = backend_.queue->Dequeue(options_.worker_id, options_.dequeue_wait);
        if (!next.ok()) {
          spdlog::warn("worker {}: dequeue failed: {}", options_.worker_id,
                       next.status().ToString());
          std::this_thread::sleep_for(options_.dequeue_wait);
          continue;
        }
        if (!next->has_value()) continue;
        if (stopping_) {  // taken while Stop() began: give it straight back
          (void)backend_.queue->Release(**next, std::chrono::milliseconds(0));
          break;
        }
        if (!Process(std::move(**next))) {  // another thread has this slot now
          std::lock_guard lock(mu_);
          --overrun_threads_;
          return;
        }
      } catch (...) {  // the backend threw (out of memory, ...): log, back off, go on
        spdlog::error("worker {}: task thread: {}", options_.worker_id,
                      ExceptionMessage(std::current_exception()));
        std::this_thread::sleep_for(options_.dequeue_wait);
      }
    }
  }

  // Takes a task through to ack, retry, hand-back or dead letter. False when the task overran
  // and a replacement thread took its slot: the calling thread must end.
  bool Process(QueueMessage message) {
    auto task_ptr = std::make_shared<RunningTask>();
    task_ptr->message = std::move(message);
    const QueueMessage& m = task_ptr->message;
    std::uint64_t slot = 0;
    {
      std::lock_guard lock(mu_);
      slot = next_slot_++;
      running_[slot] = task_ptr;
    }
    internal::Task task;
    std::string task_kind = "unknown";
    TaskEnd end;
    if (!task.ParseFromString(m.payload) || task.job_id().empty()) {
      end = {TaskEnd::kDeadLetter,
             DataLoss("task payload of {} bytes is corrupt", m.payload.size())};
    } else {
      const auto started = Clock::now();
      try {
        end = RunTask(task, *task_ptr, &task_kind);
      } catch (...) {
        end = FailAfterException(task, task_kind, std::current_exception());
      }
      if (metrics_ != nullptr && task_kind != "skipped") {
        metrics_->TaskFinished(task_kind,
                               std::chrono::duration<double>(Clock::now() - started).count());
      }
    }
    try {
      Settle(*task_ptr, task, task_kind, end);
    } catch (...) {  // unsettled: the message comes back after its visibility timeout
      spdlog::error("worker {}: settling job {} threw: {}", options_.worker_id, m.job_id,
                    ExceptionMessage(std::current_exception()));
    }
    SampleCache();
    {
      std::lock_guard lock(mu_);
      running_.erase(slot);
    }
    idle_cv_.notify_all();
    ++tasks_done_;
    return !task_ptr->replaced.load();
  }

  // A task threw: its job FAILS with INTERNAL and the exception's message.
  TaskEnd FailAfterException(const internal::Task& task, const std::string& task_kind,
                             const std::exception_ptr& error) {
    const std::string what = ExceptionMessage(error);
    spdlog::error("worker {}: job {} task {} threw: {}", options_.worker_id, task.job_id(),
                  task_kind, what);
    auto record = backend_.jobs->Get(task.job_id());
    if (!record.ok()) {
      if (record.status().code() == StatusCode::kNotFound) return Ack();
      return Retry(record.status());
    }
    return FinishOrRetry(
        *record, Failed(Internal("the {} task failed with an exception: {}", task_kind, what)));
  }

  // Acknowledges, releases or dead-letters the message as `end` says.
  void Settle(RunningTask& running, const internal::Task& task, const std::string& task_kind,
              const TaskEnd& end) {
    const QueueMessage& m = running.message;
    JobQueue& queue = *backend_.queue;
    const int interrupt = running.interrupt.load();
    if (interrupt == static_cast<int>(Interrupt::kHandedBack) ||
        interrupt == static_cast<int>(Interrupt::kOverrun) || end.kind == TaskEnd::kOverrun) {
      return;  // the monitor or Stop() settled it
    }
    Status s;
    switch (end.kind) {
      case TaskEnd::kAck:
        s = queue.Ack(m);
        break;
      case TaskEnd::kRetry: {
        const int shift = std::min(m.delivery_count - 1, 10);
        const auto delay = std::min<std::chrono::milliseconds>(
            options_.retry_backoff * (1 << std::max(shift, 0)), std::chrono::seconds(30));
        spdlog::warn("worker {}: job {} task {} will be retried in {} ms: {}", options_.worker_id,
                     m.job_id, task_kind, delay.count(), end.reason.ToString());
        if (metrics_ != nullptr) metrics_->TaskRetried(task_kind);
        s = queue.Release(m, delay);
        break;
      }
      case TaskEnd::kHandBack:
        if (task.has_run()) (void)backend_.jobs->MarkQueued(task.job_id());
        s = queue.Release(m, std::chrono::milliseconds(0));
        break;
      case TaskEnd::kOverrun:
        break;
      case TaskEnd::kDeadLetter:
        spdlog::error("worker {}: job {} task dead-lettered: {}", options_.worker_id, m.job_id,
                      end.reason.ToString());
        if (metrics_ != nullptr) metrics_->TaskDeadLettered(task_kind);
        s = queue.DeadLetter(m, end.reason);
        break;
    }
    if (!s.ok() && s.code() != StatusCode::kNotFound) {
      // The message stays in flight and comes back after its visibility timeout.
      spdlog::warn("worker {}: settling job {} failed: {}", options_.worker_id, m.job_id,
                   s.ToString());
    }
  }

  TaskEnd RunTask(const internal::Task& task, RunningTask& running, std::string* task_kind) {
    const QueueMessage& m = running.message;
    const std::string& job_id = task.job_id();
    auto record = backend_.jobs->Get(job_id);
    if (!record.ok()) {
      *task_kind = "skipped";
      if (record.status().code() == StatusCode::kNotFound) return Ack();  // expired or erased
      return Retry(record.status());
    }
    *task_kind = TaskKindName(task, record->kind);
    if (metrics_ != nullptr) {
      metrics_->TaskStarted(*task_kind, SecondsSince(m.enqueue_time));
    }
    if (IsTerminal(record->state)) return Ack();  // cancelled, or done by an earlier delivery
    {
      std::lock_guard lock(running.mu);
      running.deadline = record->deadline;
      running.limit = options_.runtime_limits.For(record->kind);
      running.limit_at = Clock::now() + running.limit;
      running.task_kind = *task_kind;
      running.job_kind = record->kind;
    }
    if (m.delivery_count > options_.max_deliveries) {
      Status s = FinishJob(
          *record, Failed(Status(StatusCode::kAborted,
                                 fmt::format("gave up after {} deliveries of a task (the worker "
                                             "died, timed out or hit backend errors each time)",
                                             m.delivery_count - 1))));
      if (!s.ok()) return Retry(s);
      return {TaskEnd::kDeadLetter,
              Status(StatusCode::kAborted, fmt::format("delivered {} times (limit {})",
                                                       m.delivery_count, options_.max_deliveries))};
    }
    if (record->deadline && WallClock::now() >= *record->deadline) {
      return FinishOrRetry(*record, DeadlineOutcome());
    }
    v1::JobSpec spec;
    if (!spec.ParseFromString(record->request)) {
      return FinishOrRetry(*record,
                           Failed(DataLoss("the stored request of job {} is corrupt", job_id)));
    }
    switch (task.step_case()) {
      case internal::Task::kRun: {
        auto started = backend_.jobs->MarkRunning(job_id, options_.worker_id);
        if (!started.ok()) {
          if (started.status().code() == StatusCode::kFailedPrecondition) return Ack();
          return Retry(started.status());
        }
        if (record->kind == JobKind::kMosaic) return PlanMosaic(*started, spec, running);
        if (record->kind == JobKind::kLocalize) return RunLocalize(*started, spec, running);
        return RunPairJob(*started, spec, running);
      }
      case internal::Task::kPair:
        return RunMosaicPair(*record, spec, task.pair(), running);
      case internal::Task::kCombine:
        return CombineMosaic(*record, spec, running);
      case internal::Task::STEP_NOT_SET:
        break;
    }
    return {TaskEnd::kDeadLetter, DataLoss("task of job {} has no step", job_id)};
  }

  static JobOutcome Failed(Status s) { return {JobState::kFailed, {}, std::move(s)}; }
  static JobOutcome DeadlineOutcome() {
    return Failed(Status(StatusCode::kDeadlineExceeded, "the job's deadline passed"));
  }

  // Writes the outcome (first terminal write wins) and counts it once.
  Status FinishJob(const JobRecord& record, const JobOutcome& outcome) {
    auto done = backend_.jobs->Finish(record.job_id, outcome);
    if (!done.ok()) {
      if (done.status().code() == StatusCode::kNotFound) return Status::Ok();
      return done.status();
    }
    if (done->applied && metrics_ != nullptr) {
      metrics_->JobCompleted(JobKindName(record.kind), JobStateName(outcome.state));
    }
    return Status::Ok();
  }

  TaskEnd FinishOrRetry(const JobRecord& record, const JobOutcome& outcome) {
    Status s = FinishJob(record, outcome);
    if (!s.ok()) return Retry(s);
    return Ack();
  }

  // After a pipeline call: the task's job was cancelled, ran out of time or was handed back.
  static std::optional<TaskEnd> Interrupted(const RunningTask& running) {
    switch (static_cast<Interrupt>(running.interrupt.load())) {
      case Interrupt::kNone:
        break;
      case Interrupt::kCancelled:
        return Ack();  // the record is terminal already
      case Interrupt::kOverrun:
        return TaskEnd{TaskEnd::kOverrun, {}};  // failed and acked by the monitor
      case Interrupt::kHandedBack:
        return TaskEnd{TaskEnd::kHandBack, {}};
    }
    return std::nullopt;
  }

  // A scene of `record`'s request: stored under its tenant's key (service/store/tenant.h), which
  // also keys the cache, so one tenant's scenes are never served to another.
  StatusOr<std::shared_ptr<const SceneGraph>> LoadScene(const JobRecord& record,
                                                        const std::string& ref) {
    bool hit = false;
    auto scene = cache_.GetOrLoad(
        SceneStoreKey(record.tenant, ref),
        [this](const std::string& r) -> StatusOr<SceneGraph> {
          SGALIGN_ASSIGN_OR_RETURN(std::string bytes, backend_.scenes->Get(r));
          SGALIGN_ASSIGN_OR_RETURN(SceneGraph decoded, DecodeStoredScene(bytes));
          // Cached scenes never change: their fingerprint is computed once, not per call.
          decoded.content_key = ComputeSceneFingerprint(decoded);
          return decoded;
        },
        &hit);
    if (metrics_ != nullptr && scene.ok()) metrics_->SceneCache(hit);
    return scene;
  }

  // A scene that cannot be loaded: gone (expired) or corrupt fails the job; a backend error
  // retries.
  TaskEnd SceneFailure(const JobRecord& record, const Status& s) {
    if (s.code() == StatusCode::kNotFound || s.code() == StatusCode::kDataLoss ||
        s.code() == StatusCode::kInvalidArgument) {
      return FinishOrRetry(record, Failed(s));
    }
    return Retry(s);
  }

  // align, overlap, register and changes: one pipeline call on a pair of scenes.
  TaskEnd RunPairJob(const JobRecord& record, const v1::JobSpec& spec, RunningTask& running) {
    const std::vector<std::string> refs = SceneRefsOfSpec(spec);
    if (refs.size() != 2) return FinishOrRetry(record, Failed(DataLoss("malformed stored spec")));
    auto source = LoadScene(record, refs[0]);
    if (!source.ok()) return SceneFailure(record, source.status());
    auto reference = LoadScene(record, refs[1]);
    if (!reference.ok()) return SceneFailure(record, reference.status());

    v1::JobResult result;
    Status failure;
    switch (spec.kind_case()) {
      case v1::JobSpec::kAlign:
      case v1::JobSpec::kOverlap: {
        const v1::AlignOptions& po =
            spec.has_align() ? spec.align().options() : spec.overlap().options();
        auto options = AlignOptionsFromProto(po);
        if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
        auto aligned = pipeline_.Align(**source, **reference, *options);
        if (auto end = Interrupted(running)) return *end;
        if (!aligned.ok()) {
          failure = aligned.status();
        } else if (spec.has_align()) {
          AlignResultToProto(*aligned, result.mutable_align());
        } else {
          OverlapResultToProto(*aligned, options->overlap_threshold, result.mutable_overlap());
        }
        break;
      }
      case v1::JobSpec::kRegistration: {
        auto options = RegisterOptionsFromProto(spec.registration().options());
        if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
        auto registered = pipeline_.Register(**source, **reference, *options);
        if (auto end = Interrupted(running)) return *end;
        if (!registered.ok()) {
          failure = registered.status();
        } else {
          CountRegistration(*registered);
          RegistrationResultToProto(*registered, result.mutable_registration());
        }
        break;
      }
      case v1::JobSpec::kChanges: {
        // Scene refs are in the spec's order: refs[0] the reference scan, refs[1] the rescan.
        auto options = ChangeDetectionOptionsFromProto(spec.changes().options());
        if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
        auto changes = DetectChanges(pipeline_, **source, **reference, *options);
        if (auto end = Interrupted(running)) return *end;
        if (!changes.ok()) {
          failure = changes.status();
        } else {
          CountRegistration(changes->registration);
          if (metrics_ != nullptr) {
            for (ChangeClass c : kChangeClasses) {
              metrics_->ChangesObjects(ChangeClassName(c), changes->counts.Of(c));
            }
          }
          ChangesResultToProto(*changes, result.mutable_changes());
        }
        break;
      }
      default:
        return FinishOrRetry(record, Failed(DataLoss("stored spec has no pair job")));
    }
    if (!failure.ok()) {
      if (IsPipelineRetryable(failure)) return Retry(failure);
      return FinishOrRetry(record, Failed(failure));
    }
    JobOutcome outcome;
    outcome.state = JobState::kSucceeded;
    result.SerializeToString(&outcome.result);
    return FinishOrRetry(record, outcome);
  }

  // localize: the scan against a scene map, or against the map built from a mosaic job's result
  // and scenes (mosaic_map.h), then Localize (localization.h).
  TaskEnd RunLocalize(const JobRecord& record, const v1::JobSpec& spec, RunningTask& running) {
    if (!spec.has_localize()) {
      return FinishOrRetry(record, Failed(DataLoss("malformed stored spec")));
    }
    const v1::LocalizeJob& job = spec.localize();
    auto options = LocalizeOptionsFromProto(job.options());
    if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
    auto scan = LoadScene(record, job.scan().scene_ref());
    if (!scan.ok()) return SceneFailure(record, scan.status());

    std::shared_ptr<const SceneGraph> map_scene;
    std::optional<MosaicMap> mosaic_map;
    MosaicMapSource source;
    if (job.map().has_scene()) {
      auto loaded = LoadScene(record, job.map().scene().scene_ref());
      if (!loaded.ok()) return SceneFailure(record, loaded.status());
      map_scene = std::move(*loaded);
    } else {
      // The mosaic job as it is now (it succeeded at submit; a terminal record never changes,
      // but it may have expired).
      auto mosaic = backend_.jobs->GetOwned(job.map().mosaic_job_id(), record.tenant);
      if (!mosaic.ok()) {
        if (mosaic.status().code() == StatusCode::kNotFound) {
          return FinishOrRetry(record, Failed(mosaic.status().WithContext("map")));
        }
        return Retry(mosaic.status());
      }
      auto made = MosaicMapSourceOf(*mosaic);
      if (!made.ok()) return FinishOrRetry(record, Failed(made.status().WithContext("map")));
      source = std::move(*made);
      std::vector<std::shared_ptr<const SceneGraph>> scenes;
      std::vector<const SceneGraph*> pointers;
      for (std::size_t i = 0; i < source.scene_refs.size(); ++i) {
        if (!source.poses[i]) {  // unplaced scenes are not in the map: not needed
          pointers.push_back(nullptr);
          continue;
        }
        auto scene = LoadScene(record, source.scene_refs[i]);
        if (!scene.ok()) {
          return SceneFailure(record, scene.status().WithContext(fmt::format(
                                          "map: scene {} of mosaic job {}", i,
                                          job.map().mosaic_job_id())));
        }
        pointers.push_back(scene->get());
        scenes.push_back(std::move(*scene));
      }
      // BuildMosaicMap skips unplaced scenes but wants a scene for each: an empty stand-in.
      const SceneGraph empty;
      for (const SceneGraph*& p : pointers) {
        if (p == nullptr) p = &empty;
      }
      auto built = BuildMosaicMap(pointers, source.poses, source.edges, options->map);
      if (!built.ok()) return FinishOrRetry(record, Failed(built.status().WithContext("map")));
      mosaic_map = std::move(*built);
    }
    const SceneGraph& map = mosaic_map ? mosaic_map->map : *map_scene;
    auto localized = Localize(pipeline_, **scan, map, options->localize);
    if (auto end = Interrupted(running)) return *end;
    if (!localized.ok()) {
      if (IsPipelineRetryable(localized.status())) return Retry(localized.status());
      return FinishOrRetry(record, Failed(localized.status()));
    }
    CountRegistration(localized->registration);
    if (metrics_ != nullptr) {
      metrics_->Localization(!localized->localized ? "not_localized"
                             : localized->map_refined ? "map_refined"
                                                      : "registered",
                             job.map().has_scene() ? "scene" : "mosaic");
    }
    v1::JobResult result;
    v1::LocalizeResult* out = result.mutable_localize();
    LocalizeResultToProto(*localized, mosaic_map ? &*mosaic_map : nullptr, source.scene_refs, out);
    if (job.map().has_scene()) {
      out->set_map_scene_ref(job.map().scene().scene_ref());
    } else {
      out->set_mosaic_job_id(job.map().mosaic_job_id());
    }
    JobOutcome outcome;
    outcome.state = JobState::kSucceeded;
    result.SerializeToString(&outcome.result);
    return FinishOrRetry(record, outcome);
  }

  // Mosaic step 1. TO_ORIGIN: one pair task per scene other than the origin (part index = scene
  // index). GLOBAL: the screening's candidate pairs, from a plan stored as part 0 (so that a
  // redelivered plan reuses it), as parts 1..M.
  TaskEnd PlanMosaic(const JobRecord& record, const v1::JobSpec& spec, RunningTask& running) {
    const int n = spec.mosaic().scenes_size();
    auto options = MosaicOptionsFromProto(spec.mosaic().options(), n);
    if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
    if (options->method == MosaicMethod::kToOrigin) return PlanMosaicToOrigin(record, spec);
    auto stored = backend_.jobs->GetPartResults(record.job_id);
    if (!stored.ok()) return Retry(stored.status());
    if (!stored->contains(0)) {
      auto planned = ScreenMosaic(record, spec, *options, running);
      if (!planned.ok()) return *planned.status_end;
      auto put = backend_.jobs->PutPartResult(record.job_id, 0, planned->SerializeAsString());
      if (!put.ok()) {
        if (put.status().code() == StatusCode::kFailedPrecondition ||
            put.status().code() == StatusCode::kNotFound) {
          return Ack();  // the job ended meanwhile (cancelled)
        }
        return Retry(put.status());
      }
      if (metrics_ != nullptr) {
        metrics_->MosaicPairs("screened", planned->screened_pairs());
        metrics_->MosaicPairs("candidate", planned->pairs_size());
      }
      stored = backend_.jobs->GetPartResults(record.job_id);  // the first plan written wins
      if (!stored.ok()) return Retry(stored.status());
    }
    internal::MosaicPlan plan;
    if (!plan.ParseFromString(stored->at(0))) {
      return FinishOrRetry(record, Failed(DataLoss("the stored mosaic plan is corrupt")));
    }
    const int total = plan.pairs_size();
    const int done = static_cast<int>(stored->size()) - 1;
    Status s = backend_.jobs->UpdateProgress(record.job_id, done, total);
    if (!s.ok()) return Retry(s);
    if (done >= total) return EnqueueCombine(record);
    EnqueueOptions follow_up;
    follow_up.exempt_from_limit = true;
    for (const internal::MosaicPair& p : plan.pairs()) {
      if (stored->contains(p.part_index())) continue;
      internal::Task pair;
      pair.set_job_id(record.job_id);
      *pair.mutable_pair() = p;
      s = backend_.queue->Enqueue(record.job_id, pair.SerializeAsString(), follow_up);
      if (!s.ok()) return Retry(s);  // a redelivery enqueues the missing pairs
    }
    return Ack();
  }

  // A step's answer or how its task ends.
  template <typename T>
  struct StepOr {
    std::optional<T> value;
    std::optional<TaskEnd> status_end;
    bool ok() const { return value.has_value(); }
    const T* operator->() const { return &*value; }
    const T& operator*() const { return *value; }
  };

  // The global plan: every scene loaded, screened by the pipeline, the candidates as pair tasks
  // (the later scene of each pair registered to the earlier).
  StepOr<internal::MosaicPlan> ScreenMosaic(const JobRecord& record, const v1::JobSpec& spec,
                                            const MosaicOptions& options, RunningTask& running) {
    StepOr<internal::MosaicPlan> out;
    std::vector<std::shared_ptr<const SceneGraph>> scenes;
    std::vector<const SceneGraph*> pointers;
    for (const v1::SceneInput& input : spec.mosaic().scenes()) {
      auto scene = LoadScene(record, input.scene_ref());
      if (!scene.ok()) {
        out.status_end = SceneFailure(record, scene.status());
        return out;
      }
      pointers.push_back(scene->get());
      scenes.push_back(std::move(*scene));
    }
    auto screened = pipeline_.ScreenMosaic(pointers, options);
    if (auto end = Interrupted(running)) {
      out.status_end = *end;
      return out;
    }
    if (!screened.ok()) {
      out.status_end = IsPipelineRetryable(screened.status())
                           ? Retry(screened.status())
                           : FinishOrRetry(record, Failed(screened.status()));
      return out;
    }
    internal::MosaicPlan plan;
    const int count = static_cast<int>(screened->pairs.candidates.size());
    for (int k = 0; k < count; ++k) {
      const ScreenedPair& c = screened->pairs.candidates[static_cast<std::size_t>(k)];
      internal::MosaicPair* p = plan.add_pairs();
      p->set_part_index(k + 1);
      p->set_src_index(c.b);
      p->set_ref_index(c.a);
      p->set_pair_count(count);
      p->set_screening_score(c.score);
    }
    plan.set_screened_pairs(screened->pairs.screened_pairs);
    for (const Eigen::Vector3f& c : screened->scene_centres) {
      for (int k = 0; k < 3; ++k) plan.add_scene_centres(c[k]);
    }
    plan.set_embed_ms(screened->embed_ms);
    plan.set_score_ms(screened->pairs.score_ms);
    spdlog::info(
        "worker {}: job {}: screened {} pairs of {} scenes in {:.1f} ms (+{:.1f} ms "
        "embedding): {} candidates",
        options_.worker_id, record.job_id, plan.screened_pairs(), spec.mosaic().scenes_size(),
        plan.score_ms(), plan.embed_ms(), count);
    out.value = std::move(plan);
    return out;
  }

  TaskEnd PlanMosaicToOrigin(const JobRecord& record, const v1::JobSpec& spec) {
    const int n = spec.mosaic().scenes_size();
    const int origin = spec.mosaic().options().origin_index();
    const int total = n - 1;
    Status s = backend_.jobs->UpdateProgress(record.job_id, 0, total);
    if (!s.ok()) return Retry(s);
    auto stored = backend_.jobs->GetPartResults(record.job_id);
    if (!stored.ok()) return Retry(stored.status());
    if (static_cast<int>(stored->size()) >= total) return EnqueueCombine(record);
    EnqueueOptions follow_up;
    follow_up.exempt_from_limit = true;
    for (int i = 0; i < n; ++i) {
      if (i == origin || stored->contains(i)) continue;
      internal::Task pair;
      pair.set_job_id(record.job_id);
      pair.mutable_pair()->set_part_index(i);
      pair.mutable_pair()->set_src_index(i);
      pair.mutable_pair()->set_ref_index(origin);
      s = backend_.queue->Enqueue(record.job_id, pair.SerializeAsString(), follow_up);
      if (!s.ok())
        return Retry(s);  // a redelivery enqueues the missing pairs (duplicates are
                          // harmless: part results are idempotent)
    }
    return Ack();
  }

  TaskEnd EnqueueCombine(const JobRecord& record) {
    internal::Task combine;
    combine.set_job_id(record.job_id);
    combine.mutable_combine();
    EnqueueOptions follow_up;
    follow_up.exempt_from_limit = true;
    Status s = backend_.queue->Enqueue(record.job_id, combine.SerializeAsString(), follow_up);
    if (!s.ok()) return Retry(s);
    return Ack();
  }

  // Mosaic step 2 (once per pair, any worker): register one scene to another, store the edge.
  // The task that stores the last pair enqueues the combine.
  TaskEnd RunMosaicPair(const JobRecord& record, const v1::JobSpec& spec,
                        const internal::MosaicPair& pair, RunningTask& running) {
    const auto& scenes = spec.mosaic().scenes();
    if (pair.src_index() < 0 || pair.src_index() >= scenes.size() || pair.ref_index() < 0 ||
        pair.ref_index() >= scenes.size()) {
      return {TaskEnd::kDeadLetter, DataLoss("mosaic pair task out of range")};
    }
    auto options = MosaicOptionsFromProto(spec.mosaic().options(), scenes.size());
    if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
    auto source = LoadScene(record, scenes[pair.src_index()].scene_ref());
    if (!source.ok()) return SceneFailure(record, source.status());
    auto reference = LoadScene(record, scenes[pair.ref_index()].scene_ref());
    if (!reference.ok()) return SceneFailure(record, reference.status());

    auto registered = pipeline_.Register(**source, **reference, options->registration);
    if (auto end = Interrupted(running)) return *end;
    v1::MosaicEdge edge;
    edge.set_src_index(pair.src_index());
    edge.set_ref_index(pair.ref_index());
    edge.set_screening_score(pair.screening_score());
    if (registered.ok()) {
      CountRegistration(*registered);
      RegistrationResultToProto(*registered, edge.mutable_registration());
    } else if (IsPipelineRetryable(registered.status())) {
      return Retry(registered.status());
    } else {
      // This pair's failure leaves its edge out; the mosaic goes on.
      RegistrationResult failed;
      failed.failure_reason = registered.status().ToString();
      RegistrationResultToProto(failed, edge.mutable_registration());
    }
    auto count =
        backend_.jobs->PutPartResult(record.job_id, pair.part_index(), edge.SerializeAsString());
    if (!count.ok()) {
      if (count.status().code() == StatusCode::kFailedPrecondition ||
          count.status().code() == StatusCode::kNotFound) {
        return Ack();  // the job ended meanwhile (cancelled)
      }
      return Retry(count.status());
    }
    // GLOBAL: part 0 is the plan; TO_ORIGIN: every part is a pair.
    const bool global = pair.pair_count() > 0;
    const int total = global ? pair.pair_count() : scenes.size() - 1;
    const int done = global ? *count - 1 : *count;
    Status s = backend_.jobs->UpdateProgress(record.job_id, done, total);
    if (!s.ok()) return Retry(s);
    if (done >= total) return EnqueueCombine(record);
    return Ack();
  }

  // Mosaic step 3: all edges stored; poses from AlignmentPipeline::CombineMosaic.
  TaskEnd CombineMosaic(const JobRecord& record, const v1::JobSpec& spec, RunningTask& running) {
    const int n = spec.mosaic().scenes_size();
    auto options = MosaicOptionsFromProto(spec.mosaic().options(), n);
    if (!options.ok()) return FinishOrRetry(record, Failed(options.status()));
    auto parts = backend_.jobs->GetPartResults(record.job_id);
    if (!parts.ok()) return Retry(parts.status());
    const bool global = options->method == MosaicMethod::kGlobal;
    internal::MosaicPlan plan;
    int expected = n - 1;
    if (global) {
      auto it = parts->find(0);
      if (it == parts->end())
        return Retry(Status(StatusCode::kAborted, "the mosaic plan is not stored"));
      if (!plan.ParseFromString(it->second)) {
        return FinishOrRetry(record, Failed(DataLoss("the stored mosaic plan is corrupt")));
      }
      expected = plan.pairs_size() + 1;
    }
    if (static_cast<int>(parts->size()) < expected) {
      return Retry(Status(StatusCode::kAborted,
                          fmt::format("{} of {} mosaic parts stored", parts->size(), expected)));
    }
    std::vector<MosaicEdge> edges;
    edges.reserve(parts->size());
    int failed = 0;
    for (const auto& [index, bytes] : *parts) {
      if (global && index == 0) continue;
      v1::MosaicEdge pe;
      if (!pe.ParseFromString(bytes)) {
        return FinishOrRetry(record, Failed(DataLoss("stored pair {} is corrupt", index)));
      }
      MosaicEdge edge;
      edge.src_index = pe.src_index();
      edge.ref_index = pe.ref_index();
      edge.registration = RegistrationResultFromProto(pe.registration());
      edge.screening_score = pe.screening_score();
      if (!edge.registration.success) ++failed;
      edges.push_back(std::move(edge));
    }
    const int candidates = static_cast<int>(edges.size());
    std::vector<Eigen::Vector3f> centres;
    if (plan.scene_centres_size() == 3 * n) {
      for (int i = 0; i < n; ++i) {
        centres.emplace_back(plan.scene_centres(3 * i), plan.scene_centres(3 * i + 1),
                             plan.scene_centres(3 * i + 2));
      }
    }
    auto combined = pipeline_.CombineMosaic(n, std::move(edges), *options, centres);
    if (auto end = Interrupted(running)) return *end;
    if (!combined.ok()) {
      if (IsPipelineRetryable(combined.status())) return Retry(combined.status());
      return FinishOrRetry(record, Failed(combined.status()));
    }
    v1::JobResult result;
    v1::MosaicResult* mosaic = result.mutable_mosaic();
    MosaicResultToProto(*combined, SceneRefsOfSpec(spec), mosaic);
    mosaic->set_method(global ? v1::MOSAIC_METHOD_GLOBAL : v1::MOSAIC_METHOD_TO_ORIGIN);
    mosaic->set_screened_pairs(global ? plan.screened_pairs() : n - 1);
    mosaic->set_candidate_pairs(candidates);
    mosaic->set_failed_pairs(failed);
    if (metrics_ != nullptr && global) {
      metrics_->MosaicPairs("kept", static_cast<std::int64_t>(combined->edges.size()));
      metrics_->MosaicPairs("rejected", static_cast<std::int64_t>(combined->rejected_edges.size()));
      metrics_->MosaicPairs("failed", failed);
    }
    JobOutcome outcome;
    outcome.state = JobState::kSucceeded;
    result.SerializeToString(&outcome.result);
    return FinishOrRetry(record, outcome);
  }

  // Monitor thread: fails the job of a task that overran, acks its message and frees its slot
  // with a replacement thread. The task thread's own outcome is discarded when its call returns.
  void EndOverrun(const std::shared_ptr<RunningTask>& task_ptr, const Status& why) {
    RunningTask& task = *task_ptr;
    int expected = static_cast<int>(Interrupt::kNone);
    if (!task.interrupt.compare_exchange_strong(expected, static_cast<int>(Interrupt::kOverrun))) {
      return;
    }
    ++tasks_overrun_;
    JobRecord record;
    record.job_id = task.message.job_id;
    {
      std::lock_guard lock(task.mu);
      if (task.job_kind) record.kind = *task.job_kind;
    }
    spdlog::warn("worker {}: job {}: {}", options_.worker_id, record.job_id, why.ToString());
    Status s = FinishJob(record, Failed(why));
    s = s.ok() ? backend_.queue->Ack(task.message)
               : backend_.queue->Release(task.message, options_.retry_backoff);
    if (!s.ok() && s.code() != StatusCode::kNotFound) {
      spdlog::warn("worker {}: settling overrun job {} failed: {}", options_.worker_id,
                   record.job_id, s.ToString());
    }
    std::lock_guard lock(mu_);
    for (auto it = running_.begin(); it != running_.end(); ++it) {
      if (it->second == task_ptr) {
        running_.erase(it);
        break;
      }
    }
    idle_cv_.notify_all();
    if (stopping_ || overrun_threads_ >= options_.parallel_tasks) return;
    ++overrun_threads_;
    task.replaced = true;
    threads_.emplace_back([this] { TaskThread(); });
  }

  // Under mu_: gives a task that overstayed the drain back to the queue.
  void HandBack(RunningTask& task) {
    int expected = static_cast<int>(Interrupt::kNone);
    task.interrupt.compare_exchange_strong(expected, static_cast<int>(Interrupt::kHandedBack));
    if (task.interrupt.load() != static_cast<int>(Interrupt::kHandedBack)) return;
    internal::Task parsed;
    if (parsed.ParseFromString(task.message.payload) && parsed.has_run()) {
      (void)backend_.jobs->MarkQueued(parsed.job_id());
    }
    Status s = backend_.queue->Release(task.message, std::chrono::milliseconds(0));
    spdlog::info("worker {}: handed job {} back: {}", options_.worker_id, task.message.job_id,
                 s.ToString());
  }

  void MonitorThread() {
    std::unique_lock lock(mu_);
    while (!monitor_stop_) {
      monitor_cv_.wait_for(lock, options_.monitor_interval);
      if (monitor_stop_) break;
      std::vector<std::shared_ptr<RunningTask>> tasks;
      tasks.reserve(running_.size());
      for (auto& [id, task] : running_) tasks.push_back(task);
      lock.unlock();
      for (const auto& task : tasks) Check(task);
      SampleCache();
      lock.lock();
    }
  }

  void CountRegistration(const RegistrationResult& r) {
    if (metrics_ != nullptr) metrics_->Registration(RegistrationSeedName(r.seed), r.success);
  }

  void SampleCache() {
    if (metrics_ == nullptr) return;
    const PipelineCacheStats stats = pipeline_.cache_stats();
    metrics_->SampleEmbeddingCache(stats.hits, stats.misses, stats.entries);
  }

  // Cancellation, deadline and heartbeat of one running task (monitor thread).
  void Check(const std::shared_ptr<RunningTask>& task_ptr) {
    RunningTask& task = *task_ptr;
    if (task.interrupt.load() != static_cast<int>(Interrupt::kNone)) return;
    std::optional<Status> overrun;
    {
      std::lock_guard lock(task.mu);
      if (task.deadline && WallClock::now() >= *task.deadline) {
        overrun = Status(StatusCode::kDeadlineExceeded, "the job's deadline passed");
      } else if (task.limit_at && Clock::now() >= *task.limit_at) {
        overrun =
            Status(StatusCode::kDeadlineExceeded,
                   fmt::format("the {} task ran longer than the server's limit of {} s",
                               task.task_kind, std::chrono::duration<double>(task.limit).count()));
      }
    }
    if (overrun) {
      EndOverrun(task_ptr, *overrun);
      return;
    }
    auto record = backend_.jobs->Get(task.message.job_id);
    if (record.ok() && record->state == JobState::kCancelled) {
      int expected = 0;
      task.interrupt.compare_exchange_strong(expected, static_cast<int>(Interrupt::kCancelled));
      return;
    }
    if (Clock::now() - task.last_touch >= options_.heartbeat_interval) {
      task.last_touch = Clock::now();
      (void)backend_.queue->Touch(task.message);
    }
  }

  ServiceBackend& backend_;
  const AlignmentPipeline& pipeline_;
  ServiceMetrics* const metrics_;
  WorkerOptions options_;
  SceneCache cache_;

  std::mutex control_mu_;  // serialises Start() and Stop()
  bool started_ = false;   // guarded by control_mu_
  std::thread monitor_;    // guarded by control_mu_
  std::atomic<bool> stopping_{false};
  std::atomic<std::int64_t> tasks_done_{0};
  std::atomic<std::int64_t> tasks_overrun_{0};

  std::mutex mu_;
  std::condition_variable idle_cv_;  // running_ became smaller
  std::condition_variable monitor_cv_;
  std::map<std::uint64_t, std::shared_ptr<RunningTask>> running_;  // guarded by mu_
  std::list<std::thread> threads_;  // task threads, replacements included; guarded by mu_
  int overrun_threads_ = 0;         // threads whose slot was given to a replacement; guarded by mu_
  std::uint64_t next_slot_ = 0;     // guarded by mu_
  bool monitor_stop_ = false;       // guarded by mu_
};

WorkerLoop::WorkerLoop(ServiceBackend& backend, const AlignmentPipeline& pipeline,
                       ServiceMetrics* metrics, WorkerOptions options)
    : impl_(std::make_unique<Impl>(backend, pipeline, metrics, std::move(options))) {}

WorkerLoop::~WorkerLoop() { Stop(); }

Status WorkerLoop::Start() { return impl_->Start(); }
void WorkerLoop::Stop() { impl_->Stop(); }
const std::string& WorkerLoop::worker_id() const { return impl_->worker_id(); }
std::int64_t WorkerLoop::tasks_done() const { return impl_->tasks_done(); }
std::int64_t WorkerLoop::tasks_overrun() const { return impl_->tasks_overrun(); }

std::chrono::milliseconds TaskRuntimeLimits::For(JobKind kind) const {
  switch (kind) {
    case JobKind::kAlign:
      return align;
    case JobKind::kOverlap:
      return overlap;
    case JobKind::kRegister:
      return registration;
    case JobKind::kMosaic:
      return mosaic;
    case JobKind::kLocalize:  // a node matching, a registration and the refinement on the map
      return registration;
    case JobKind::kChanges:  // a registration and the classification of its objects
      return registration;
  }
  return align;
}

}  // namespace sgalign::service
