#include "tests/service/redis/redis_service_harness.h"

#include <fstream>
#include <sstream>
#include <thread>
#include <type_traits>

#include "sgalign/v1/sgalign.pb.h"

#ifndef SGALIGN_SCRIPTED_WORKER_BINARY
#error "SGALIGN_SCRIPTED_WORKER_BINARY must name the sgalign-scripted-worker executable"
#endif

namespace sgalign::testing {

v1::SceneGraph MakeScene(const std::string& scene_id, const std::vector<std::string>& labels) {
  v1::SceneGraph scene;
  scene.set_scene_id(scene_id);
  int id = 1;
  for (const std::string& label : labels) {
    v1::SceneObject* object = scene.add_objects();
    object->set_id(id);
    object->set_label(label);
    for (int p = 0; p < 8; ++p) {
      object->mutable_points()->add_xyz(static_cast<float>(id) + 0.01F * static_cast<float>(p));
      object->mutable_points()->add_xyz(static_cast<float>(p % 2) * 0.1F);
      object->mutable_points()->add_xyz(static_cast<float>(p / 4) * 0.1F);
    }
    ++id;
  }
  return scene;
}

v1::SubmitJobRequest AlignRequest(const std::vector<std::string>& source_labels,
                                  const std::string& tag) {
  v1::SubmitJobRequest request;
  v1::AlignJob* align = request.mutable_spec()->mutable_align();
  *align->mutable_source()->mutable_scene() = MakeScene("source" + tag, source_labels);
  *align->mutable_reference()->mutable_scene() =
      MakeScene("reference" + tag, {"chair", "table", "lamp"});
  return request;
}

void RedisServiceTest::SetUp() {
  RedisServerTest::SetUp();
  if (HasFatalFailure()) return;
  logs_ = std::make_unique<TempDir>();
  auto backend = redis::CreateRedisBackend(FrontEndOptions());
  ASSERT_TRUE(backend.ok()) << backend.status().ToString();
  backend_ = std::make_unique<service::ServiceBackend>(std::move(backend).value());
  api_ = std::make_unique<service::AlignmentApi>(*backend_, nullptr, service::ApiOptions{});
}

void RedisServiceTest::TearDown() {
  api_.reset();
  backend_.reset();
  RedisServerTest::TearDown();
}

redis::RedisBackendOptions RedisServiceTest::FrontEndOptions() const {
  redis::RedisBackendOptions options;
  options.redis = server_->Config();
  options.redis.key_prefix = "sgalign:";  // the workers' (default) prefix
  options.queue.visibility_timeout = std::chrono::seconds(2);
  return options;
}

ChildProcess RedisServiceTest::StartWorker(const WorkerProcessOptions& options) {
  std::vector<std::string> argv = {SGALIGN_SCRIPTED_WORKER_BINARY,
                                   "--redis",
                                   server_->url(),
                                   "--worker-id",
                                   options.worker_id,
                                   "--concurrency",
                                   std::to_string(options.concurrency),
                                   "--visibility-timeout-s",
                                   std::to_string(options.visibility_timeout_s),
                                   "--heartbeat-s",
                                   std::to_string(options.heartbeat_s),
                                   "--drain-timeout-s",
                                   std::to_string(options.drain_timeout_s),
                                   "--max-deliveries",
                                   std::to_string(options.max_deliveries),
                                   "--metrics-listen",
                                   options.metrics_listen,
                                   "--log-level",
                                   "debug"};
  auto child = ChildProcess::Spawn(argv, logs_->path() / (options.worker_id + ".log"),
                                   {"SGALIGN_TEST_SLOW_MS=" + std::to_string(options.slow_ms)});
  EXPECT_TRUE(child.ok()) << child.status().ToString();
  return child.ok() ? std::move(child).value() : ChildProcess();
}

std::string RedisServiceTest::WorkerLog(const std::string& worker_id) const {
  std::ifstream in(logs_->path() / (worker_id + ".log"));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string RedisServiceTest::Submit(const v1::SubmitJobRequest& request) {
  auto job = api_->SubmitJob("default", request);
  EXPECT_TRUE(job.ok()) << job.status().ToString();
  return job.ok() ? job->job_id() : std::string();
}

service::JobRecord RedisServiceTest::WaitUntil(
    const std::string& job_id, const std::function<bool(const service::JobRecord&)>& done) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  std::uint64_t version = 0;
  service::JobRecord last;
  while (std::chrono::steady_clock::now() < give_up) {
    auto record = backend_->jobs->WaitForChange(job_id, version, std::chrono::seconds(1));
    if (!record.ok()) {
      ADD_FAILURE() << "job " << job_id << ": " << record.status().ToString();
      return last;
    }
    last = *record;
    if (done(last)) return last;
    version = last.version;
  }
  ADD_FAILURE() << "job " << job_id << " still " << service::JobStateName(last.state)
                << " after 90 s";
  return last;
}

service::JobRecord RedisServiceTest::WaitUntilTerminal(const std::string& job_id) {
  return WaitUntil(job_id,
                   [](const service::JobRecord& r) { return service::IsTerminal(r.state); });
}

namespace {

// Reads `fetch` every 20 ms until `done` holds of what it returns, 30 s at most, and returns
// the last value read; a failed read is a test failure (`what` names the read). The caller says
// what is missing when `done` still does not hold.
template <typename Fetch, typename Done>
auto PollQueue(const char* what, Fetch fetch, Done done) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  std::decay_t<decltype(*fetch())> last{};
  while (std::chrono::steady_clock::now() < give_up) {
    auto value = fetch();
    if (!value.ok()) {
      ADD_FAILURE() << what << ": " << value.status().ToString();
      return last;
    }
    last = std::move(*value);
    if (done(last)) return last;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return last;
}

}  // namespace

service::QueueStats RedisServiceTest::WaitUntilQueueIsEmpty() {
  const service::QueueStats stats = PollQueue(
      "queue stats", [&] { return backend_->queue->Stats(); },
      [](const service::QueueStats& s) { return s.depth() == 0; });
  if (stats.depth() != 0)
    ADD_FAILURE() << "the queue still holds " << stats.depth() << " tasks after 30 s";
  return stats;
}

std::vector<service::DeadLetter> RedisServiceTest::WaitForDeadLetters(std::size_t count) {
  std::vector<service::DeadLetter> letters = PollQueue(
      "dead letters",
      [&] { return backend_->queue->ListDeadLetters(static_cast<int>(count) + 10); },
      [&](const std::vector<service::DeadLetter>& l) { return l.size() >= count; });
  if (letters.size() < count) {
    ADD_FAILURE() << "only " << letters.size() << " dead letters after 30 s, expected " << count;
  }
  return letters;
}

int RedisServiceTest::AlignResultPid(const service::JobRecord& record) {
  v1::JobResult result;
  if (!result.ParseFromString(record.result) || !result.has_align()) return -1;
  return static_cast<int>(result.align().match_ms());
}

}  // namespace sgalign::testing
