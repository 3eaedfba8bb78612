#include "service/store/embedded_stores.h"

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <tuple>
#include <unordered_map>

#include <fmt/format.h>

#include "service/queue/job_admission.h"
#include "service/store/tenant.h"

namespace sgalign::service {
namespace {

std::int64_t Nanos(WallTime t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

// Page tokens are "<create_time ns>:<job id>" of the last job of the previous page; pages are
// ordered newest first, ties by job id descending.
std::string PageToken(const JobRecord& r) {
  return fmt::format("{}:{}", Nanos(r.create_time), r.job_id);
}

bool ParsePageToken(const std::string& token, std::int64_t* nanos, std::string* id) {
  const auto colon = token.find(':');
  if (colon == std::string::npos || colon == 0) return false;
  try {
    std::size_t used = 0;
    *nanos = std::stoll(token.substr(0, colon), &used);
    if (used != colon) return false;
  } catch (...) {
    return false;
  }
  *id = token.substr(colon + 1);
  return !id->empty();
}

class EmbeddedJobStore final : public JobStore {
 public:
  explicit EmbeddedJobStore(const EmbeddedStoreOptions& options) : options_(options) {
    if (!options_.now) options_.now = [] { return WallClock::now(); };
  }

  StatusOr<CreateJobResult> Create(JobRecord record) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    const std::string index_key = IdempotencyIndexKey(record.tenant, record.idempotency_key);
    if (!record.idempotency_key.empty()) {
      auto it = by_key_.find(index_key);
      if (it != by_key_.end()) {
        const JobRecord& existing = jobs_.at(it->second).record;
        if (existing.request_digest != record.request_digest) {
          return Status(StatusCode::kAlreadyExists,
                        fmt::format("idempotency key '{}' was used for job {} with a different "
                                    "request",
                                    record.idempotency_key, existing.job_id));
        }
        return CreateJobResult{existing, false};
      }
    }
    SGALIGN_ASSIGN_OR_RETURN(std::string id, NewJobId());  // 128 bits of the CSPRNG
    while (jobs_.contains(id)) {
      SGALIGN_ASSIGN_OR_RETURN(id, NewJobId());
    }
    record.job_id = id;
    record.tenant = std::string(TenantOrDefault(record.tenant));
    record.state = JobState::kQueued;
    record.attempts = 0;
    record.error = Status::Ok();
    record.result.clear();
    record.create_time = options_.now();
    record.start_time.reset();
    record.end_time.reset();
    record.version = 1;
    if (!record.idempotency_key.empty()) by_key_[index_key] = id;
    jobs_[id].record = record;
    cv_.notify_all();
    NotifyChanged(id);
    return CreateJobResult{std::move(record), true};
  }

  Status Erase(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    auto it = jobs_.find(job_id);
    if (it == jobs_.end()) return NotFound("job {} not found", job_id);
    EraseLocked(it);
    cv_.notify_all();
    NotifyChanged(job_id);
    return Status::Ok();
  }

  StatusOr<JobRecord> Get(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    return slot->record;
  }

  StatusOr<JobListPage> List(const JobListFilter& filter) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    const int page_size = std::clamp(filter.page_size, 1, 1000);
    std::int64_t after_nanos = 0;
    std::string after_id;
    const bool paged = !filter.page_token.empty();
    if (paged && !ParsePageToken(filter.page_token, &after_nanos, &after_id)) {
      return InvalidArgument("malformed page token '{}'", filter.page_token);
    }
    std::vector<const JobRecord*> matching;
    for (const auto& [id, slot] : jobs_) {
      const JobRecord& r = slot.record;
      if (filter.tenant && TenantOrDefault(r.tenant) != TenantOrDefault(*filter.tenant)) continue;
      if (filter.state && r.state != *filter.state) continue;
      if (filter.kind && r.kind != *filter.kind) continue;
      if (paged && std::make_tuple(Nanos(r.create_time), r.job_id) >=
                       std::make_tuple(after_nanos, after_id)) {
        continue;
      }
      matching.push_back(&r);
    }
    std::sort(matching.begin(), matching.end(), [](const JobRecord* a, const JobRecord* b) {
      return std::make_tuple(Nanos(a->create_time), a->job_id) >
             std::make_tuple(Nanos(b->create_time), b->job_id);
    });
    JobListPage page;
    for (const JobRecord* r : matching) {
      if (static_cast<int>(page.jobs.size()) == page_size) {
        page.next_page_token = PageToken(page.jobs.back());
        break;
      }
      JobRecord summary = *r;
      summary.request.clear();
      summary.result.clear();
      page.jobs.push_back(std::move(summary));
    }
    return page;
  }

  StatusOr<JobRecord> MarkRunning(const std::string& job_id,
                                  const std::string& worker_id) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    JobRecord& r = slot->record;
    if (IsTerminal(r.state)) {
      return FailedPrecondition("job {} is already {}", job_id, JobStateName(r.state));
    }
    r.state = JobState::kRunning;
    ++r.attempts;
    r.worker_id = worker_id;
    if (!r.start_time) r.start_time = options_.now();
    Changed(r);
    return r;
  }

  Status MarkQueued(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    JobRecord& r = slot->record;
    if (r.state != JobState::kRunning) return Status::Ok();
    r.state = JobState::kQueued;
    Changed(r);
    return Status::Ok();
  }

  Status UpdateProgress(const std::string& job_id, std::int32_t done, std::int32_t total) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    JobRecord& r = slot->record;
    if (IsTerminal(r.state)) return Status::Ok();
    const JobProgress before = r.progress;
    r.progress.done = std::max(r.progress.done, done);
    if (total > 0) r.progress.total = total;
    if (r.progress.done != before.done || r.progress.total != before.total) Changed(r);
    return Status::Ok();
  }

  StatusOr<FinishResult> Finish(const std::string& job_id, const JobOutcome& outcome) override {
    if (!IsTerminal(outcome.state)) {
      return InvalidArgument("Finish() needs a terminal state, got {}",
                             JobStateName(outcome.state));
    }
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    JobRecord& r = slot->record;
    if (IsTerminal(r.state)) return FinishResult{r, false};
    r.state = outcome.state;
    r.result = outcome.state == JobState::kSucceeded ? outcome.result : std::string();
    r.error = outcome.state == JobState::kSucceeded ? Status::Ok() : outcome.error;
    r.end_time = options_.now();
    if (outcome.state == JobState::kSucceeded && r.progress.total > 0) {
      r.progress.done = r.progress.total;
    }
    Changed(r);
    return FinishResult{r, true};
  }

  StatusOr<JobRecord> Cancel(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    JobRecord& r = slot->record;
    if (IsTerminal(r.state)) return r;
    r.state = JobState::kCancelled;
    r.error = Status(StatusCode::kCancelled, "cancelled by client");
    r.end_time = options_.now();
    Changed(r);
    return r;
  }

  StatusOr<JobRecord> WaitForChange(const std::string& job_id, std::uint64_t known_version,
                                    std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mu_);
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
      if (slot->record.version > known_version) return slot->record;
      if (cv_.wait_until(lock, until) == std::cv_status::timeout) {
        SGALIGN_ASSIGN_OR_RETURN(Slot * again, Find(job_id));
        return again->record;
      }
    }
  }

  StatusOr<std::int32_t> PutPartResult(const std::string& job_id, std::int32_t part_index,
                                       std::string bytes) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    if (IsTerminal(slot->record.state)) {
      return FailedPrecondition("job {} is already {}", job_id, JobStateName(slot->record.state));
    }
    slot->parts.try_emplace(part_index, std::move(bytes));
    return static_cast<std::int32_t>(slot->parts.size());
  }

  StatusOr<std::map<std::int32_t, std::string>> GetPartResults(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(Slot * slot, Find(job_id));
    return slot->parts;
  }

  StatusOr<std::int64_t> Count() override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    return static_cast<std::int64_t>(jobs_.size());
  }

 private:
  struct Slot {
    JobRecord record;
    std::map<std::int32_t, std::string> parts;
  };

  bool Expired(const JobRecord& r) const {
    return IsTerminal(r.state) && r.end_time && *r.end_time + options_.result_ttl <= options_.now();
  }

  StatusOr<Slot*> Find(const std::string& job_id) {
    auto it = jobs_.find(job_id);
    if (it == jobs_.end()) return NotFound("job '{}' not found", job_id);
    if (Expired(it->second.record)) {
      EraseLocked(it);
      return NotFound("job '{}' not found (its result expired)", job_id);
    }
    return &it->second;
  }

  void EraseLocked(std::unordered_map<std::string, Slot>::iterator it) {
    const JobRecord& r = it->second.record;
    const std::string key = IdempotencyIndexKey(r.tenant, r.idempotency_key);
    if (!key.empty()) {
      auto k = by_key_.find(key);
      if (k != by_key_.end() && k->second == it->first) by_key_.erase(k);
    }
    jobs_.erase(it);
  }

  // At most once a second: drops expired terminal records.
  void PurgeExpired() {
    const WallTime now = options_.now();
    if (now - last_purge_ < std::chrono::seconds(1)) return;
    last_purge_ = now;
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      auto next = std::next(it);
      if (Expired(it->second.record)) EraseLocked(it);
      it = next;
    }
  }

  void Changed(JobRecord& r) {
    ++r.version;
    cv_.notify_all();
    NotifyChanged(r.job_id);
  }

  EmbeddedStoreOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::unordered_map<std::string, Slot> jobs_;           // guarded by mu_
  std::unordered_map<std::string, std::string> by_key_;  // index key -> job id; mu_
  WallTime last_purge_{};                                // guarded by mu_
};

class EmbeddedSceneStore final : public SceneStore {
 public:
  explicit EmbeddedSceneStore(const EmbeddedStoreOptions& options) : options_(options) {
    if (!options_.now) options_.now = [] { return WallClock::now(); };
  }

  StatusOr<bool> Put(const std::string& scene_ref, std::string bytes) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    const WallTime now = options_.now();
    auto it = scenes_.find(scene_ref);
    if (it != scenes_.end() && !Expired(it->second)) {
      it->second.last_used = now;
      return false;
    }
    const auto size = static_cast<std::int64_t>(bytes.size());
    if (bytes_ + size > options_.max_scene_bytes) {
      return ResourceExhausted("the scene store is full ({} of {} bytes used)", bytes_,
                               options_.max_scene_bytes);
    }
    if (it != scenes_.end()) {  // expired, not purged yet: replace
      bytes_ -= static_cast<std::int64_t>(it->second.bytes.size());
      scenes_.erase(it);
    }
    bytes_ += size;
    scenes_.emplace(scene_ref, Entry{std::move(bytes), now});
    return true;
  }

  StatusOr<std::string> Get(const std::string& scene_ref) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    auto it = scenes_.find(scene_ref);
    if (it == scenes_.end() || Expired(it->second)) {
      return NotFound("scene '{}' not found (never uploaded, or expired)", scene_ref);
    }
    it->second.last_used = options_.now();
    return it->second.bytes;
  }

  StatusOr<bool> Contains(const std::string& scene_ref) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    auto it = scenes_.find(scene_ref);
    return it != scenes_.end() && !Expired(it->second);
  }

  StatusOr<bool> Touch(const std::string& scene_ref) override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    auto it = scenes_.find(scene_ref);
    if (it == scenes_.end() || Expired(it->second)) return false;
    it->second.last_used = options_.now();
    return true;
  }

  StatusOr<SceneStoreStats> Stats() override {
    std::lock_guard lock(mu_);
    PurgeExpired();
    return SceneStoreStats{static_cast<std::int64_t>(scenes_.size()), bytes_};
  }

 private:
  struct Entry {
    std::string bytes;
    WallTime last_used{};
  };

  bool Expired(const Entry& e) const { return e.last_used + options_.scene_ttl <= options_.now(); }

  // At most once a second: drops scenes unused for scene_ttl.
  void PurgeExpired() {
    const WallTime now = options_.now();
    if (now - last_purge_ < std::chrono::seconds(1)) return;
    last_purge_ = now;
    for (auto it = scenes_.begin(); it != scenes_.end();) {
      if (Expired(it->second)) {
        bytes_ -= static_cast<std::int64_t>(it->second.bytes.size());
        it = scenes_.erase(it);
      } else {
        ++it;
      }
    }
  }

  EmbeddedStoreOptions options_;
  std::mutex mu_;
  std::unordered_map<std::string, Entry> scenes_;  // guarded by mu_
  std::int64_t bytes_ = 0;                         // guarded by mu_
  WallTime last_purge_{};                          // guarded by mu_
};

}  // namespace

std::unique_ptr<JobStore> NewEmbeddedJobStore(const EmbeddedStoreOptions& options) {
  return std::make_unique<EmbeddedJobStore>(options);
}

std::unique_ptr<SceneStore> NewEmbeddedSceneStore(const EmbeddedStoreOptions& options) {
  return std::make_unique<EmbeddedSceneStore>(options);
}

}  // namespace sgalign::service
