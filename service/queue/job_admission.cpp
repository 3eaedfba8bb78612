#include "service/queue/job_admission.h"

#include <array>
#include <mutex>

#include <fmt/format.h>
#include <openssl/rand.h>

namespace sgalign::service {
namespace {

class LockedJobAdmission final : public JobAdmission {
 public:
  LockedJobAdmission(JobStore& jobs, JobQueue& queue) : jobs_(jobs), queue_(queue) {}

  StatusOr<CreateJobResult> Admit(JobRecord record, const TaskForJob& task_for) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(CreateJobResult created, jobs_.Create(std::move(record)));
    if (!created.created) return created;  // admitted earlier, in this same critical section
    EnqueueOptions lane;
    lane.lane = LaneOf(created.record.kind);
    Status enqueued = queue_.Enqueue(created.record.job_id, task_for(created.record.job_id), lane);
    if (!enqueued.ok()) {
      (void)jobs_.Erase(created.record.job_id);  // as if never submitted
      return enqueued;
    }
    return created;
  }

  StatusOr<std::vector<std::string>> SweepOrphans(std::chrono::milliseconds grace,
                                                  const TaskForJob& task_for) override {
    std::lock_guard lock(mu_);  // no admission between the check and the enqueue
    const WallTime cutoff = WallClock::now() - grace;
    std::vector<std::string> swept;
    JobListFilter filter;
    filter.state = JobState::kQueued;
    filter.page_size = 1000;
    for (int page = 0; page < kMaxPagesPerSweep; ++page) {
      SGALIGN_ASSIGN_OR_RETURN(JobListPage listed, jobs_.List(filter));
      for (const JobRecord& r : listed.jobs) {
        if (r.create_time > cutoff) continue;
        SGALIGN_ASSIGN_OR_RETURN(bool held, queue_.HoldsTaskOf(r.job_id));
        if (held) continue;
        EnqueueOptions exempt;
        exempt.exempt_from_limit = true;
        exempt.lane = LaneOf(r.kind);
        SGALIGN_RETURN_IF_ERROR(queue_.Enqueue(r.job_id, task_for(r.job_id), exempt));
        swept.push_back(r.job_id);
      }
      if (listed.next_page_token.empty()) break;
      filter.page_token = listed.next_page_token;
    }
    return swept;
  }

 private:
  static constexpr int kMaxPagesPerSweep = 10;

  JobStore& jobs_;
  JobQueue& queue_;
  std::mutex mu_;  // makes Create + Enqueue (+ Erase) one step
};

}  // namespace

std::unique_ptr<JobAdmission> NewLockedJobAdmission(JobStore& jobs, JobQueue& queue) {
  return std::make_unique<LockedJobAdmission>(jobs, queue);
}

StatusOr<std::string> NewJobId() {
  std::array<unsigned char, 16> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1) {
    return Internal("the random number generator failed to make a job id");
  }
  std::string id = "job-";
  for (unsigned char b : bytes) id += fmt::format("{:02x}", b);
  return id;
}

}  // namespace sgalign::service
