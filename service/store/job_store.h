// JobStore: the job records (job_record.h) and their results. One interface, two backends:
// embedded (embedded_stores.h) and Redis (service/redis/).
//
// Contract every backend implements:
// - Create() assigns a fresh job id. With a non-empty idempotency key, a second Create() with the
//   same key and the same tenant returns the existing record (created = false) instead of making
//   a new job, as long as that record exists; if the stored request_digest differs, it fails with
//   ALREADY_EXISTS. Keys of different tenants never meet (IdempotencyIndexKey, tenant.h).
// - The record's tenant is stored with it and returned by Get() and List(); List() with a tenant
//   in its filter returns that tenant's jobs only. GetOwned() is the read of the API: another
//   tenant's job is NOT_FOUND, with the same message as an unknown id.
// - State changes follow job_record.h. Terminal records never change: Finish() on a terminal
//   record returns it unchanged (applied = false), so a result written twice by two deliveries
//   of one message is stored once (idempotent result writes).
// - Every change increments JobRecord::version and wakes WaitForChange() callers. Change
//   listeners (below) hear of the changes made through the same store object.
// - Terminal records (their result and part results included) expire `result_ttl` after they
//   ended; Get() of an expired or unknown id is NOT_FOUND. Non-terminal records do not expire.
// - Backend failures are UNAVAILABLE (callers retry).
//
// Thread-safety: every method may be called concurrently from any thread, from any process
// sharing the backend.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "service/job_record.h"
#include "sgalign/core/status.h"

namespace sgalign::service {

struct CreateJobResult {
  JobRecord record;
  bool created = true;  // false: the idempotency key named an existing job, returned as is
};

struct FinishResult {
  JobRecord record;
  bool applied = true;  // false: the job was already terminal; nothing changed
};

struct JobListFilter {
  std::optional<std::string> tenant;  // "default" also matches records without a tenant
  std::optional<JobState> state;
  std::optional<JobKind> kind;
  int page_size = 50;             // clamped to [1, 1000]
  std::string page_token;         // from the previous page; empty = first page
};

struct JobListPage {
  std::vector<JobRecord> jobs;    // newest first; `request` and `result` left empty
  std::string next_page_token;    // empty = no more
};

class JobStore {
 public:
  virtual ~JobStore() = default;
  JobStore() = default;
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // Stores a new QUEUED record from `record` (job_id, version, state and times are assigned).
  virtual StatusOr<CreateJobResult> Create(JobRecord record) = 0;

  // Removes a record that never reached a worker (the front end could not enqueue it), and its
  // idempotency key. NOT_FOUND if unknown.
  virtual Status Erase(const std::string& job_id) = 0;

  virtual StatusOr<JobRecord> Get(const std::string& job_id) = 0;

  // Get() for a request of `tenant`: NOT_FOUND "job '<id>' not found" when the job is unknown,
  // expired or another tenant's, so the answer says nothing about other tenants' jobs.
  StatusOr<JobRecord> GetOwned(const std::string& job_id, std::string_view tenant);

  virtual StatusOr<JobListPage> List(const JobListFilter& filter) = 0;

  // QUEUED or RUNNING -> RUNNING (a redelivery after a dead worker restarts it), attempts + 1,
  // worker_id set, start_time set on the first start. FAILED_PRECONDITION on a terminal record
  // (the caller acks and skips the message).
  virtual StatusOr<JobRecord> MarkRunning(const std::string& job_id,
                                          const std::string& worker_id) = 0;

  // RUNNING -> QUEUED: the worker handed the job back (shutdown, retryable error). No-op on any
  // other state.
  virtual Status MarkQueued(const std::string& job_id) = 0;

  // Progress of a non-terminal job. `done` never goes down: the store keeps the maximum, so
  // concurrent workers reporting out of order are harmless. A total of 0 keeps the stored total.
  virtual Status UpdateProgress(const std::string& job_id, std::int32_t done,
                                std::int32_t total) = 0;

  // Writes the terminal outcome unless the record is already terminal (then applied = false).
  virtual StatusOr<FinishResult> Finish(const std::string& job_id, const JobOutcome& outcome) = 0;

  // Cancels a non-terminal job at once (state CANCELLED, error CANCELLED "cancelled by client");
  // workers notice through Get() and stop. A terminal record is returned unchanged.
  virtual StatusOr<JobRecord> Cancel(const std::string& job_id) = 0;

  // Returns the record as soon as its version is greater than `known_version` (at once if it
  // already is), or the current record when `timeout` passes first.
  virtual StatusOr<JobRecord> WaitForChange(const std::string& job_id,
                                            std::uint64_t known_version,
                                            std::chrono::milliseconds timeout) = 0;

  // Part results of a fan-out job (mosaic pairs), keyed by part index. Idempotent: storing a part
  // index that exists keeps the first bytes. Returns the number of distinct parts stored.
  // FAILED_PRECONDITION if the job is terminal; NOT_FOUND if unknown.
  virtual StatusOr<std::int32_t> PutPartResult(const std::string& job_id, std::int32_t part_index,
                                               std::string bytes) = 0;
  virtual StatusOr<std::map<std::int32_t, std::string>> GetPartResults(
      const std::string& job_id) = 0;

  // Number of records held (metrics).
  virtual StatusOr<std::int64_t> Count() = 0;

  // Change notification for waiters in this process, so that they need not wait for their next
  // poll: `listener` is called with the job id after each change made through this store object
  // (the new record is visible to Get() by then). Changes made by other processes sharing the
  // backend are not reported, so waiters must still poll. A listener may run on any thread with
  // the store's internal lock held: it must be quick and must not call into the store.
  // Returns an id for RemoveChangeListener(); once that returns, the listener is not running and
  // is not called again.
  std::uint64_t AddChangeListener(std::function<void(const std::string& job_id)> listener);
  void RemoveChangeListener(std::uint64_t listener_id);

 protected:
  // Backends call this after every change they make.
  void NotifyChanged(const std::string& job_id);

 private:
  std::mutex listeners_mu_;
  std::map<std::uint64_t, std::function<void(const std::string&)>> listeners_;  // listeners_mu_
  std::uint64_t next_listener_id_ = 1;                                          // listeners_mu_
};

}  // namespace sgalign::service
