// The processes of the Redis soak (redis_soak.cpp): a redis-server with the shipped persistence
// settings (deploy/compose.yaml: appendonly yes, appendfsync everysec, save "", noeviction) in a
// fresh temp dir on a free loopback port, one front end (`sgalign-server --workers 0`) and a
// fixed number of `sgalign-worker` processes, each started, SIGKILLed and started again by pid.
//
// Thread-safety: none; every method must be called from the thread that started the fleet (a
// child process gets SIGKILL when the thread that spawned it exits: child_process.h).
// Ownership: the fleet owns its processes; its destructor kills the workers and the front end and
// stops Redis, and the temp dir goes with it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "service/redis/redis_connection.h"
#include "sgalign/core/status.h"
#include "tests/service/redis/child_process.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::bench {

struct SoakFleetOptions {
  std::string server_binary;  // sgalign-server
  std::string worker_binary;  // sgalign-worker
  std::string model;          // the workers' --model; empty: their default (the shipped model)
  int workers = 2;
  int worker_concurrency = 1;
  int visibility_timeout_s = 3;
  int heartbeat_s = 1;
  std::filesystem::path log_dir;  // the front end's and the workers' logs (appended)
  std::string worker_log_level = "info";
};

// The redis-server arguments the soak adds to the fixture's `--appendonly yes --appendfsync
// everysec --save ""`: compose.yaml's memory settings.
std::vector<std::string> ShippedRedisMemoryArgs();

class SoakFleet {
 public:
  // Redis first, then the front end (ready once it wrote its port file), then the workers.
  static StatusOr<std::unique_ptr<SoakFleet>> Start(const SoakFleetOptions& options);
  ~SoakFleet();
  SoakFleet(const SoakFleet&) = delete;
  SoakFleet& operator=(const SoakFleet&) = delete;

  int grpc_port() const { return grpc_port_; }
  const testing::RedisServer& redis() const { return *redis_; }
  // A connection of the soak's own to Redis (default key prefix), for its reads.
  redis::RedisConnection& connection() { return *connection_; }
  // "redis-server X.Y.Z" as the server reports it.
  StatusOr<std::string> RedisVersion();

  // SIGKILL of redis-server, then a start on the same port and data dir; ready once it answers
  // PING (the AOF replayed).
  Status KillRedis();
  Status StartRedisAgain();

  std::string WorkerId(int slot) const;
  // Tasks the worker in `slot` holds: the pending entries of its consumer in both lanes.
  StatusOr<std::int64_t> TasksHeldBy(int slot);
  // SIGKILL of the worker in `slot`, then a new one (a new worker id) in its place.
  Status KillAndRestartWorker(int slot);
  // SIGSTOP / SIGCONT of the worker in `slot`: a hung worker that wakes up later.
  Status FreezeWorker(int slot);
  Status ThawWorker(int slot);
  // Starts again the workers that exited by themselves and returns a line for each ("worker
  // <id> exited by itself with code <n>"; 128 + N: signal N); FAILED_PRECONDITION when the front
  // end exited.
  StatusOr<std::vector<std::string>> Supervise();

 private:
  explicit SoakFleet(SoakFleetOptions options) : options_(std::move(options)) {}
  Status StartFrontEnd();
  Status StartWorker(int slot);

  SoakFleetOptions options_;
  std::unique_ptr<testing::RedisServer> redis_;
  std::unique_ptr<redis::RedisConnection> connection_;
  testing::ChildProcess front_end_;
  int grpc_port_ = 0;
  std::vector<testing::ChildProcess> workers_;
  std::vector<int> generation_;  // starts of each worker slot so far
};

}  // namespace sgalign::bench
