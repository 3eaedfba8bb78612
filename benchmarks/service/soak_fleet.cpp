#include "benchmarks/service/soak_fleet.h"

#include <signal.h>

#include <chrono>
#include <fstream>
#include <thread>

#include <fmt/format.h>

#include "service/redis/redis_keys.h"

namespace sgalign::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Pending entries of `consumer` in one stream of the group: XPENDING's summary form answers
// [count, first id, last id, [[consumer, count], ...]].
StatusOr<std::int64_t> PendingOf(redis::RedisConnection& connection, const std::string& stream,
                                 const std::string& consumer) {
  SGALIGN_ASSIGN_OR_RETURN(redis::RedisReply reply,
                           connection.Command({"XPENDING", stream, redis::kConsumerGroup}));
  if (reply.is_error()) return std::int64_t{0};  // no stream or group yet: nothing pending
  if (!reply.is_array() || reply.elements.size() < 4 || !reply.elements[3].is_array()) {
    return std::int64_t{0};
  }
  for (const redis::RedisReply& entry : reply.elements[3].elements) {
    if (entry.is_array() && entry.elements.size() == 2 &&
        entry.elements[0].AsString() == std::optional<std::string>(consumer)) {
      return entry.elements[1].AsInteger().value_or(0);
    }
  }
  return std::int64_t{0};
}

}  // namespace

std::vector<std::string> ShippedRedisMemoryArgs() {
  return {"--maxmemory", "2gb", "--maxmemory-policy", "noeviction"};
}

StatusOr<std::unique_ptr<SoakFleet>> SoakFleet::Start(const SoakFleetOptions& options) {
  std::unique_ptr<SoakFleet> fleet(new SoakFleet(options));
  testing::RedisServerOptions redis_options;
  redis_options.appendfsync = "everysec";
  redis_options.extra_args = ShippedRedisMemoryArgs();
  SGALIGN_ASSIGN_OR_RETURN(fleet->redis_, testing::RedisServer::Start(redis_options));
  redis::RedisConfig config = fleet->redis_->Config();
  config.key_prefix = redis::RedisConfig{}.key_prefix;  // the binaries' prefix
  fleet->connection_ = std::make_unique<redis::RedisConnection>(config);
  SGALIGN_RETURN_IF_ERROR(fleet->StartFrontEnd());
  fleet->workers_.resize(static_cast<std::size_t>(options.workers));
  fleet->generation_.assign(static_cast<std::size_t>(options.workers), 0);
  for (int slot = 0; slot < options.workers; ++slot) {
    SGALIGN_RETURN_IF_ERROR(fleet->StartWorker(slot));
  }
  return fleet;
}

SoakFleet::~SoakFleet() {
  for (testing::ChildProcess& worker : workers_) worker.Kill();
  front_end_.Kill();
}

StatusOr<std::string> SoakFleet::RedisVersion() {
  SGALIGN_ASSIGN_OR_RETURN(redis::RedisReply reply, connection_->Call({"INFO", "server"}));
  const std::string text = reply.AsString().value_or("");
  const std::string key = "redis_version:";
  const auto at = text.find(key);
  if (at == std::string::npos) return Internal("INFO server has no redis_version");
  const auto end = text.find_first_of("\r\n", at);
  return "redis-server " + text.substr(at + key.size(), end - at - key.size());
}

Status SoakFleet::StartFrontEnd() {
  const std::filesystem::path ports = options_.log_dir / "frontend.ports";
  std::filesystem::remove(ports);
  SGALIGN_ASSIGN_OR_RETURN(
      front_end_,
      testing::ChildProcess::Spawn({options_.server_binary, "--redis", redis_->url(), "--workers",
                                    "0", "--listen", "127.0.0.1:0", "--rest-listen", "off",
                                    "--port-file", ports.string(), "--log-level", "warn"},
                                   options_.log_dir / "frontend.log"));
  const auto give_up = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < give_up) {
    std::ifstream in(ports);
    std::string name;
    int port = 0;
    while (in >> name >> port) {
      if (name == "grpc") grpc_port_ = port;
    }
    if (grpc_port_ > 0) return Status::Ok();
    int code = 0;
    if (front_end_.HasExited(&code)) {
      return Internal("sgalign-server exited with code {} (log: {})", code,
                      (options_.log_dir / "frontend.log").string());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return Status(StatusCode::kDeadlineExceeded, "sgalign-server wrote no port file within 60 s");
}

std::string SoakFleet::WorkerId(int slot) const {
  return fmt::format("soak-worker-{}-{}", slot, generation_[static_cast<std::size_t>(slot)]);
}

Status SoakFleet::StartWorker(int slot) {
  ++generation_[static_cast<std::size_t>(slot)];
  const std::string id = WorkerId(slot);
  std::vector<std::string> argv = {options_.worker_binary,
                                   "--redis",
                                   redis_->url(),
                                   "--worker-id",
                                   id,
                                   "--concurrency",
                                   std::to_string(options_.worker_concurrency),
                                   "--visibility-timeout-s",
                                   std::to_string(options_.visibility_timeout_s),
                                   "--heartbeat-s",
                                   std::to_string(options_.heartbeat_s),
                                   "--metrics-listen",
                                   "off",
                                   "--log-level",
                                   options_.worker_log_level};
  if (!options_.model.empty()) {
    argv.push_back("--model");
    argv.push_back(options_.model);
  }
  SGALIGN_ASSIGN_OR_RETURN(
      workers_[static_cast<std::size_t>(slot)],
      testing::ChildProcess::Spawn(argv, options_.log_dir / fmt::format("worker-{}.log", slot)));
  return Status::Ok();
}

Status SoakFleet::KillRedis() { return redis_->Kill(); }

Status SoakFleet::StartRedisAgain() { return redis_->StartAgain(); }

StatusOr<std::int64_t> SoakFleet::TasksHeldBy(int slot) {
  const redis::RedisKeys keys(connection_->config().key_prefix);
  const std::string consumer = WorkerId(slot);
  SGALIGN_ASSIGN_OR_RETURN(const std::int64_t priority,
                           PendingOf(*connection_, keys.PriorityQueue(), consumer));
  SGALIGN_ASSIGN_OR_RETURN(const std::int64_t bulk,
                           PendingOf(*connection_, keys.Queue(), consumer));
  return priority + bulk;
}

Status SoakFleet::KillAndRestartWorker(int slot) {
  workers_[static_cast<std::size_t>(slot)].Kill();
  return StartWorker(slot);
}

Status SoakFleet::FreezeWorker(int slot) {
  const pid_t pid = workers_[static_cast<std::size_t>(slot)].pid();
  if (pid <= 0 || ::kill(pid, SIGSTOP) != 0) return Internal("cannot stop worker {}", slot);
  return Status::Ok();
}

Status SoakFleet::ThawWorker(int slot) {
  const pid_t pid = workers_[static_cast<std::size_t>(slot)].pid();
  if (pid <= 0 || ::kill(pid, SIGCONT) != 0) return Internal("cannot resume worker {}", slot);
  return Status::Ok();
}

StatusOr<std::vector<std::string>> SoakFleet::Supervise() {
  int code = 0;
  if (front_end_.HasExited(&code)) {
    return FailedPrecondition("sgalign-server exited with code {} (log: {})", code,
                              (options_.log_dir / "frontend.log").string());
  }
  std::vector<std::string> exits;
  for (int slot = 0; slot < options_.workers; ++slot) {
    if (workers_[static_cast<std::size_t>(slot)].HasExited(&code)) {
      exits.push_back(fmt::format("worker {} exited by itself with code {}", WorkerId(slot), code));
      SGALIGN_RETURN_IF_ERROR(StartWorker(slot));
    }
  }
  return exits;
}

}  // namespace sgalign::bench
