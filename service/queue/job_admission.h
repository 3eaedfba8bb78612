// JobAdmission: makes a job exist. Its record (JobStore::Create, idempotency key included) and
// its first task (JobQueue::Enqueue) are written as one atomic step: after Admit() either both
// are there or neither is, so no record waits QUEUED for a task that was never enqueued, and an
// idempotency key never names such a job.
//   embedded: NewLockedJobAdmission(), one critical section over the store and the queue (every
//             admission of the process goes through it).
//   Redis:    service/redis/ (one Lua script writes the record, the key and the stream entry).
//
// SweepOrphans() is the safety net behind that guarantee: a QUEUED record older than `grace`
// that has no task in the queue (written by an older version that created and enqueued in two
// steps, or whose task was dropped by hand or by a fault) gets a new first task, exempt from the
// depth limit (the job was accepted). The worker's bounded retries and the job's deadline then
// end it as any other job. AlignmentServer runs it periodically (JobSweeper, job_sweeper.h).
//
// Also: NewJobId(), the job ids every backend assigns (128 bits from the OS CSPRNG, via
// OpenSSL's RAND_bytes).
//
// Thread-safety: Admit() may be called concurrently. Ownership: the store and the queue are
// borrowed and must outlive the admission.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "service/queue/job_queue.h"
#include "service/store/job_store.h"

namespace sgalign::service {

// The serialized first task of the job with this id.
using TaskForJob = std::function<std::string(const std::string& job_id)>;

class JobAdmission {
 public:
  virtual ~JobAdmission() = default;
  JobAdmission() = default;
  JobAdmission(const JobAdmission&) = delete;
  JobAdmission& operator=(const JobAdmission&) = delete;

  // Creates the record (as JobStore::Create) and enqueues task_for(job id) under the queue's
  // depth limit. created = false: the idempotency key named an existing job (enqueued when it
  // was admitted); nothing new is enqueued. RESOURCE_EXHAUSTED when the queue is full and
  // UNAVAILABLE when the backend fails: nothing was created.
  virtual StatusOr<CreateJobResult> Admit(JobRecord record, const TaskForJob& task_for) = 0;

  // Re-enqueues task_for(id) for every QUEUED record created more than `grace` ago that has no
  // task in the queue; looks at a bounded batch of records per call (call it periodically).
  // Returns the ids it re-enqueued. Safe to run from several front ends at once.
  virtual StatusOr<std::vector<std::string>> SweepOrphans(std::chrono::milliseconds grace,
                                                          const TaskForJob& task_for) = 0;
};

// Create, Enqueue, and Erase when the enqueue fails, all under one mutex.
std::unique_ptr<JobAdmission> NewLockedJobAdmission(JobStore& jobs, JobQueue& queue);

// "job-" and 32 hex digits of RAND_bytes. Aborts the call with INTERNAL only if the CSPRNG
// fails (it does not on Linux once booted).
StatusOr<std::string> NewJobId();

}  // namespace sgalign::service
