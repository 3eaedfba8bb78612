// A real redis-server for tests: started on a free loopback port with AOF persistence in a
// fresh temp directory, ready once PING answers, stopped by its pid at the end.
//
//   auto server = RedisServer::Start();          // StatusOr<std::unique_ptr<RedisServer>>
//   RedisConfig config = server->Config();       // points the backend at it, own key prefix
//   server->Restart();                           // stop (SIGTERM) and start on the same port
//                                                // and data dir: AOF replays the data
//
// RedisServerTest is a GoogleTest fixture holding one server per test.
// Not thread-safe; one owner. The server dies with the test process (PR_SET_PDEATHSIG).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "service/redis/redis_config.h"
#include "sgalign/core/status.h"
#include "tests/service/redis/child_process.h"

namespace sgalign::testing {

struct RedisServerOptions {
  // "always" makes every acknowledged write durable before the reply, so a SIGKILLed server
  // loses nothing; "everysec" is Redis' default.
  std::string appendfsync = "everysec";
  // Further redis-server arguments (e.g. {"--maxmemory-policy", "noeviction"}), appended.
  std::vector<std::string> extra_args;
};

class RedisServer {
 public:
  static StatusOr<std::unique_ptr<RedisServer>> Start(RedisServerOptions options = {});
  ~RedisServer();
  RedisServer(const RedisServer&) = delete;
  RedisServer& operator=(const RedisServer&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return process_.pid(); }
  bool running() const { return process_.running(); }
  const std::filesystem::path& data_dir() const { return dir_.path(); }
  // redis://127.0.0.1:<port>/0
  std::string url() const;
  // A backend config pointing at this server, with short reconnect backoff for tests.
  redis::RedisConfig Config() const;

  // SIGTERM: Redis flushes the AOF and exits. Then the same port is free to start again.
  Status Stop();
  // SIGKILL: no flush; what survives depends on appendfsync.
  Status Kill();
  // Starts again (after Stop/Kill) on the same port and data directory; waits for PING.
  Status StartAgain();
  // Stop() then StartAgain().
  Status Restart();

 private:
  RedisServer(RedisServerOptions options, int port) : options_(std::move(options)), port_(port) {}
  Status Launch();
  Status WaitUntilReady();

  RedisServerOptions options_;
  int port_;
  TempDir dir_;
  ChildProcess process_;
};

// A free TCP port on 127.0.0.1 (bound and released; the caller binds it next).
StatusOr<int> FindFreeLoopbackPort();

class RedisServerTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  // Options for the server of this fixture; override to change.
  virtual RedisServerOptions ServerOptions() const { return {}; }

  std::unique_ptr<RedisServer> server_;
};

}  // namespace sgalign::testing
