#include "tests/service/redis/redis_server_fixture.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "service/redis/redis_connection.h"

#ifndef SGALIGN_REDIS_SERVER_BINARY
#define SGALIGN_REDIS_SERVER_BINARY "redis-server"
#endif

namespace sgalign::testing {
namespace {

std::string RedisServerBinary() {
  if (const char* path = std::getenv("SGALIGN_REDIS_SERVER")) return path;
  return SGALIGN_REDIS_SERVER_BINARY;
}

std::string LogTail(const std::filesystem::path& log, std::size_t max_chars = 2000) {
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  std::string all = text.str();
  return all.size() <= max_chars ? all : all.substr(all.size() - max_chars);
}

}  // namespace

StatusOr<int> FindFreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return Internal("socket: {}", std::strerror(errno));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    const std::string error = std::strerror(errno);
    close(fd);
    return Internal("cannot find a free loopback port: {}", error);
  }
  close(fd);
  return static_cast<int>(ntohs(address.sin_port));
}

StatusOr<std::unique_ptr<RedisServer>> RedisServer::Start(RedisServerOptions options) {
  // The port is free when found, but another process could take it before redis-server binds
  // it: try a few ports.
  Status last;
  for (int attempt = 0; attempt < 5; ++attempt) {
    SGALIGN_ASSIGN_OR_RETURN(int port, FindFreeLoopbackPort());
    std::unique_ptr<RedisServer> server(new RedisServer(options, port));
    last = server->Launch();
    if (last.ok()) return server;
  }
  return last;
}

RedisServer::~RedisServer() {
  if (process_.running()) process_.Stop(SIGTERM);
}

std::string RedisServer::url() const { return fmt::format("redis://127.0.0.1:{}/0", port_); }

redis::RedisConfig RedisServer::Config() const {
  redis::RedisConfig config;
  config.endpoint.host = "127.0.0.1";
  config.endpoint.port = port_;
  config.key_prefix = "sgalign-test:";
  config.connect_timeout = std::chrono::milliseconds(1000);
  config.reconnect.initial_backoff = std::chrono::milliseconds(20);
  config.reconnect.max_backoff = std::chrono::milliseconds(200);
  config.reconnect.deadline = std::chrono::milliseconds(20000);
  return config;
}

Status RedisServer::Launch() {
  const std::filesystem::path log = dir_.path() / "redis.log";
  std::vector<std::string> argv = {RedisServerBinary(),
                                   "--port",
                                   std::to_string(port_),
                                   "--bind",
                                   "127.0.0.1",
                                   "--dir",
                                   dir_.path().string(),
                                   "--appendonly",
                                   "yes",
                                   "--appendfsync",
                                   options_.appendfsync,
                                   "--save",
                                   "",
                                   "--daemonize",
                                   "no",
                                   "--logfile",
                                   log.string()};
  argv.insert(argv.end(), options_.extra_args.begin(), options_.extra_args.end());
  SGALIGN_ASSIGN_OR_RETURN(process_, ChildProcess::Spawn(argv, dir_.path() / "redis.stdout"));
  return WaitUntilReady();
}

Status RedisServer::WaitUntilReady() {
  redis::RedisConfig config = Config();
  config.reconnect.deadline = std::chrono::milliseconds(0);  // one attempt per poll
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    int code = 0;
    if (process_.HasExited(&code)) {
      return Internal("redis-server on port {} exited with code {}: {}{}", port_, code,
                      LogTail(dir_.path() / "redis.log"), LogTail(dir_.path() / "redis.stdout"));
    }
    redis::RedisConnection connection(config);
    auto reply = connection.Command({"PING"});
    // While loading the AOF Redis answers "-LOADING"; ready means a real PONG.
    if (reply.ok() && reply->AsString() == std::optional<std::string>("PONG")) {
      return Status::Ok();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  process_.Kill();
  return Internal("redis-server on port {} did not answer PING within 30 s: {}", port_,
                  LogTail(dir_.path() / "redis.log"));
}

Status RedisServer::Stop() {
  const int code = process_.Stop(SIGTERM);
  if (code != 0) return Internal("redis-server exited with code {} on SIGTERM", code);
  return Status::Ok();
}

Status RedisServer::Kill() {
  process_.Kill();
  return Status::Ok();
}

Status RedisServer::StartAgain() {
  if (process_.running()) return FailedPrecondition("redis-server is still running");
  return Launch();
}

Status RedisServer::Restart() {
  SGALIGN_RETURN_IF_ERROR(Stop());
  return StartAgain();
}

void RedisServerTest::SetUp() {
  auto server = RedisServer::Start(ServerOptions());
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  server_ = std::move(server).value();
}

void RedisServerTest::TearDown() { server_.reset(); }

}  // namespace sgalign::testing
