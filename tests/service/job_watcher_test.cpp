// JobWatcher: a change made through the store it watches is reported without waiting for the
// next poll; a change the store cannot report (made by another process) is found by the poll;
// timeouts end a watch.
#include "service/api/job_watcher.h"

#include <future>
#include <memory>

#include <gtest/gtest.h>

#include "service/store/embedded_stores.h"

namespace sgalign::service {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

// Generous: only a broken watcher waits this long. No assertion is made on the time taken.
constexpr auto kFailAfter = std::chrono::seconds(60);
constexpr auto kNeverPolls = std::chrono::hours(1);

JobRecord Request() {
  JobRecord r;
  r.kind = JobKind::kAlign;
  r.request = "payload";
  r.request_digest = "digest";
  return r;
}

// Forwards to another store without reporting its changes, as a store shared with another
// process does for that process' changes.
class UnreportingStore final : public JobStore {
 public:
  explicit UnreportingStore(JobStore& inner) : inner_(inner) {}
  StatusOr<CreateJobResult> Create(JobRecord r) override { return inner_.Create(std::move(r)); }
  Status Erase(const std::string& id) override { return inner_.Erase(id); }
  StatusOr<JobRecord> Get(const std::string& id) override { return inner_.Get(id); }
  StatusOr<JobListPage> List(const JobListFilter& f) override { return inner_.List(f); }
  StatusOr<JobRecord> MarkRunning(const std::string& id, const std::string& w) override {
    return inner_.MarkRunning(id, w);
  }
  Status MarkQueued(const std::string& id) override { return inner_.MarkQueued(id); }
  Status UpdateProgress(const std::string& id, std::int32_t d, std::int32_t t) override {
    return inner_.UpdateProgress(id, d, t);
  }
  StatusOr<FinishResult> Finish(const std::string& id, const JobOutcome& o) override {
    return inner_.Finish(id, o);
  }
  StatusOr<JobRecord> Cancel(const std::string& id) override { return inner_.Cancel(id); }
  StatusOr<JobRecord> WaitForChange(const std::string& id, std::uint64_t v,
                                    milliseconds t) override {
    return inner_.WaitForChange(id, v, t);
  }
  StatusOr<std::int32_t> PutPartResult(const std::string& id, std::int32_t p,
                                       std::string b) override {
    return inner_.PutPartResult(id, p, std::move(b));
  }
  StatusOr<std::map<std::int32_t, std::string>> GetPartResults(const std::string& id) override {
    return inner_.GetPartResults(id);
  }
  StatusOr<std::int64_t> Count() override { return inner_.Count(); }

 private:
  JobStore& inner_;
};

TEST(JobWatcher, AChangeThroughTheStoreIsReportedWithoutWaitingForAPoll) {
  auto store = NewEmbeddedJobStore();
  JobWatcher watcher(*store, kNeverPolls);
  const JobRecord job = store->Create(Request())->record;
  // The first read (at Watch) reports the current record; let it pass before the change.
  std::promise<void> first_read;
  std::promise<JobRecord> finished;
  bool first = true;
  watcher.Watch(job.job_id, job.version, Clock::now() + kFailAfter,
                [&](JobWatcher::Event event, const StatusOr<JobRecord>& record) {
                  if (event != JobWatcher::Event::kChanged || !record.ok()) return false;
                  if (first) {
                    first = false;
                    first_read.set_value();
                  }
                  if (IsTerminal(record->state)) {
                    finished.set_value(*record);
                    return false;
                  }
                  return true;
                });
  ASSERT_TRUE(store->MarkRunning(job.job_id, "worker-1").ok());
  ASSERT_EQ(first_read.get_future().wait_for(kFailAfter), std::future_status::ready);
  JobOutcome outcome;
  outcome.result = "result";
  ASSERT_TRUE(store->Finish(job.job_id, outcome).ok());
  auto done = finished.get_future();
  ASSERT_EQ(done.wait_for(kFailAfter), std::future_status::ready);
  EXPECT_EQ(done.get().result, "result");
}

TEST(JobWatcher, WaitingOnAFinishedJobAnswersAtOnceWithoutAPoll) {
  auto store = NewEmbeddedJobStore();
  const JobRecord job = store->Create(Request())->record;
  JobOutcome outcome;
  outcome.result = "done";
  ASSERT_TRUE(store->Finish(job.job_id, outcome).ok());
  JobWatcher watcher(*store, kNeverPolls);
  auto waited = std::async(std::launch::async, [&] {
    return watcher.WaitBlocking(job.job_id, Clock::now() + kFailAfter);
  });
  ASSERT_EQ(waited.wait_for(kFailAfter), std::future_status::ready);
  auto record = waited.get();
  ASSERT_TRUE(record.ok());
  EXPECT_EQ(record->state, JobState::kSucceeded);
}

TEST(JobWatcher, AChangeTheStoreCannotReportIsFoundByThePoll) {
  auto inner = NewEmbeddedJobStore();
  UnreportingStore store(*inner);
  JobWatcher watcher(store, milliseconds(10));
  const JobRecord job = inner->Create(Request())->record;
  auto waited = std::async(std::launch::async, [&] {
    return watcher.WaitBlocking(job.job_id, Clock::now() + kFailAfter);
  });
  JobOutcome outcome;
  outcome.state = JobState::kFailed;
  outcome.error = Status(StatusCode::kInvalidArgument, "bad scene");
  ASSERT_TRUE(inner->Finish(job.job_id, outcome).ok());
  ASSERT_EQ(waited.wait_for(kFailAfter), std::future_status::ready);
  auto record = waited.get();
  ASSERT_TRUE(record.ok());
  EXPECT_EQ(record->state, JobState::kFailed);
  EXPECT_EQ(record->error.code(), StatusCode::kInvalidArgument);
}

TEST(JobWatcher, AWatchWhoseTimeIsUpEndsTimedOutWithTheCurrentRecord) {
  auto store = NewEmbeddedJobStore();
  JobWatcher watcher(*store, milliseconds(10));
  const JobRecord job = store->Create(Request())->record;
  auto record = watcher.WaitBlocking(job.job_id, Clock::now() + milliseconds(30));
  ASSERT_TRUE(record.ok());
  EXPECT_EQ(record->state, JobState::kQueued);
}

TEST(JobWatcher, UnwatchOfNoWatchReturnsAtOnce) {
  auto store = NewEmbeddedJobStore();
  JobWatcher watcher(*store, milliseconds(10));
  // 0 is what a caller holds when it never began a watch (a stream refused before it started).
  auto done = std::async(std::launch::async, [&] { watcher.Unwatch(0); });
  EXPECT_EQ(done.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  watcher.Stop();
}

TEST(JobWatcher, AnUnknownJobEndsTheWatchWithNotFound) {
  auto store = NewEmbeddedJobStore();
  JobWatcher watcher(*store, kNeverPolls);
  auto waited = std::async(std::launch::async, [&] {
    return watcher.WaitBlocking("job-does-not-exist", Clock::now() + kFailAfter);
  });
  ASSERT_EQ(waited.wait_for(kFailAfter), std::future_status::ready);
  EXPECT_EQ(waited.get().status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace sgalign::service
