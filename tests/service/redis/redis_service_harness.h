// The service over Redis for end-to-end and fault tests: a real redis-server (fixture), the
// front end's AlignmentApi in this process, and worker processes (`sgalign-scripted-worker`:
// the sgalign-worker process around a ScriptedPipeline) started and killed by pid.
//
// Not thread-safe; one per test.
#pragma once

#include <chrono>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "service/api/alignment_api.h"
#include "service/queue/job_queue.h"
#include "service/redis/redis_backend.h"
#include "tests/service/redis/child_process.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::testing {

// A small valid scene: one object per label (8 points each), ids 1..n.
v1::SceneGraph MakeScene(const std::string& scene_id, const std::vector<std::string>& labels);

// An align job of two inline scenes; `source_labels` steer the ScriptedPipeline.
v1::SubmitJobRequest AlignRequest(const std::vector<std::string>& source_labels,
                                  const std::string& tag = "");

struct WorkerProcessOptions {
  std::string worker_id;
  int concurrency = 2;
  int visibility_timeout_s = 2;
  int heartbeat_s = 1;
  int drain_timeout_s = 5;
  int max_deliveries = 5;
  int slow_ms = 3000;
  std::string metrics_listen = "off";
};

class RedisServiceTest : public RedisServerTest {
 protected:
  void SetUp() override;
  void TearDown() override;

  // Backend options of the front end in this process (override before SetUp runs it).
  virtual redis::RedisBackendOptions FrontEndOptions() const;

  // Starts a worker process on this test's Redis.
  ChildProcess StartWorker(const WorkerProcessOptions& options);
  std::string WorkerLog(const std::string& worker_id) const;

  std::string Submit(const v1::SubmitJobRequest& request);
  // Waits (bounded: 90 s, a hang guard) until the job is terminal; returns its record.
  service::JobRecord WaitUntilTerminal(const std::string& job_id);
  // Waits (bounded) until `done(record)` holds.
  service::JobRecord WaitUntil(const std::string& job_id,
                               const std::function<bool(const service::JobRecord&)>& done);
  // A worker stores a job's end before it settles the job's task in the queue (so that a crash
  // in between never loses the end), so the queue lags the record by a moment. These wait
  // (bounded: 30 s) for the queue to catch up.
  // Until no task is queued, delayed or in flight; returns the stats then.
  service::QueueStats WaitUntilQueueIsEmpty();
  // Until the dead-letter stream holds at least `count` letters; returns the newest first.
  std::vector<service::DeadLetter> WaitForDeadLetters(std::size_t count);
  // The pid stored in a ScriptedPipeline align result.
  static int AlignResultPid(const service::JobRecord& record);

  std::unique_ptr<TempDir> logs_;
  std::unique_ptr<service::ServiceBackend> backend_;
  std::unique_ptr<service::AlignmentApi> api_;
};

}  // namespace sgalign::testing
