// The job record: what the service knows about one submitted job, independent of the queue and
// store backend that holds it. Start here to see the job lifecycle.
//
//   submit --> QUEUED --(a worker takes it)--> RUNNING --> SUCCEEDED | FAILED | CANCELLED
//                 |  ^                            |
//                 |  +---- handed back -----------+   (worker shutdown, retryable error)
//                 +--> CANCELLED                      (cancel before a worker took it)
//
// SUCCEEDED, FAILED and CANCELLED are terminal: a terminal record never changes again (the first
// terminal write wins, see JobStore::Finish), which is what makes result writes idempotent under
// at-least-once delivery.
//
// The request and the result are carried as opaque bytes (serialized sgalign.v1 protos, see
// proto/sgalign/v1/sgalign.proto): the queue and store layers never parse them, so a backend
// needs no protobuf dependency.
//
// Values only; no shared state.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::service {

using WallClock = std::chrono::system_clock;
using WallTime = WallClock::time_point;

// The job kinds of the API (sgalign.v1.JobKind). Values are stable: stores may persist them.
enum class JobKind : int { kAlign = 1, kOverlap = 2, kRegister = 3, kMosaic = 4, kLocalize = 5,
                       kChanges = 6 };

// The lifecycle states (sgalign.v1.JobState). Values are stable: stores may persist them.
enum class JobState : int {
  kQueued = 1,
  kRunning = 2,
  kSucceeded = 3,
  kFailed = 4,
  kCancelled = 5,
};

// "align", "overlap", "register", "mosaic", "localize", "changes": the label value used in
// metrics and logs.
std::string_view JobKindName(JobKind kind);
// "queued", "running", "succeeded", "failed", "cancelled".
std::string_view JobStateName(JobState state);
std::optional<JobKind> JobKindFromName(std::string_view name);
std::optional<JobState> JobStateFromName(std::string_view name);
bool IsValidJobKind(int value);
bool IsValidJobState(int value);

inline bool IsTerminal(JobState state) {
  return state == JobState::kSucceeded || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

struct JobProgress {
  std::int32_t done = 0;   // e.g. mosaic pairs registered
  std::int32_t total = 0;  // 0 = not known yet
};

struct JobRecord {
  std::string job_id;                 // assigned by the store on Create()
  JobKind kind = JobKind::kAlign;
  JobState state = JobState::kQueued;
  std::int32_t attempts = 0;          // times a worker started it (MarkRunning)
  Status error;                       // set when FAILED (or CANCELLED, with the reason)
  JobProgress progress;

  std::string tenant;                 // who submitted it (store/tenant.h); empty = "default"
  std::string idempotency_key;        // empty = none; unique per tenant
  std::string request_digest;         // hex SHA-256 of `request`: same key + other digest = conflict
  std::string request;                // opaque serialized job request (scenes by reference)
  std::string result;                 // opaque serialized result, set when SUCCEEDED

  WallTime create_time{};
  std::optional<WallTime> start_time;  // first MarkRunning
  std::optional<WallTime> end_time;    // when it became terminal
  std::optional<WallTime> deadline;    // the job fails with DEADLINE_EXCEEDED after this
  std::string worker_id;               // the worker that last started it

  // Incremented by the store on every change; WaitForChange() compares against it.
  std::uint64_t version = 0;
};

// What a worker (or a cancel) writes when a job ends.
struct JobOutcome {
  JobState state = JobState::kSucceeded;  // must be terminal
  std::string result;                     // SUCCEEDED only
  Status error;                           // FAILED / CANCELLED: code and message for the client
};

}  // namespace sgalign::service
