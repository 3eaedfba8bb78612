// The `sgalign-server` binary as a process: it starts with flags on ports it picks itself
// (--port-file), serves /healthz and /readyz, runs the real alignment pipeline, says in its log
// which model it serves, and exits cleanly on SIGTERM.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// sgalign-server with `flags` plus port 0 everywhere and a port file; stdout and stderr go to
// a log file. Stopped with SIGTERM by the test (or SIGKILL by the destructor).
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> flags) {
    dir_ = fs::temp_directory_path() /
           ("sgalign-server-process-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::vector<std::string> argv = {SGALIGN_SERVER_BINARY,    "--listen",    "127.0.0.1:0",
                                     "--rest-listen",          "127.0.0.1:0", "--port-file",
                                     (dir_ / "ports").string()};
    argv.insert(argv.end(), flags.begin(), flags.end());
    const std::string log = (dir_ / "server.log").string();
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> args;
      for (std::string& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  ~ServerProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    fs::remove_all(dir_);
  }

  // The ports from the port file, once it appears (up to a minute on a loaded machine); empty
  // if the server exited or never wrote it.
  std::map<std::string, int> WaitForPorts() {
    for (int i = 0; i < 600; ++i) {
      std::ifstream in(dir_ / "ports");
      std::map<std::string, int> ports;
      std::string name;
      int port = 0;
      while (in >> name >> port) ports[name] = port;
      if (!ports.empty()) return ports;
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return {};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return {};
  }

  // SIGTERM, then the exit code (-1 when it did not exit normally).
  int Terminate() {
    if (pid_ <= 0 || ::kill(pid_, SIGTERM) != 0) return -1;
    int status = 0;
    const pid_t reaped = ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return reaped > 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string Log() const {
    std::ifstream in(dir_ / "server.log");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  fs::path dir_;
  pid_t pid_ = -1;
};

TEST(ServerProcess, ServesProbesAndShutsDownCleanlyOnSigterm) {
  ServerProcess server({"--workers", "0", "--log-level", "info"});
  const auto ports = server.WaitForPorts();
  ASSERT_TRUE(ports.count("grpc") && ports.count("rest")) << server.Log();
  EXPECT_GT(ports.at("grpc"), 0);
  httplib::Client http("127.0.0.1", ports.at("rest"));
  auto ready = http.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  auto health = http.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  auto jobs = http.Get("/v1/jobs");
  ASSERT_TRUE(jobs);
  EXPECT_EQ(jobs->status, 200);
  EXPECT_EQ(server.Terminate(), 0);
}

// A scene of `n` box-shaped objects of 80 points each, ids from 1, shifted by `dx` along x.
json BoxScene(const std::string& id, int n, float dx) {
  json objects = json::array();
  for (int o = 0; o < n; ++o) {
    json xyz = json::array();
    for (int p = 0; p < 80; ++p) {
      const float u = static_cast<float>(p % 9) / 8.F;
      const float v = static_cast<float>(p / 9) / 8.F;
      xyz.push_back(dx + 1.5F * static_cast<float>(o) + 0.4F * u + 0.1F * std::sin(7.F * v));
      xyz.push_back(0.3F * static_cast<float>(o % 3) + 0.5F * v);
      xyz.push_back(0.2F * u * v + 0.05F * static_cast<float>(o));
    }
    objects.push_back(
        {{"id", o + 1}, {"label", o % 2 == 0 ? "chair" : "table"}, {"points", {{"xyz", xyz}}}});
  }
  json relationships = json::array();
  for (int o = 1; o < n; ++o) {
    relationships.push_back({{"subjectId", o}, {"objectId", o + 1}, {"predicate", 1}});
  }
  return {{"sceneId", id}, {"objects", objects}, {"relationships", relationships}};
}

TEST(ServerProcess, ServesTheRealPipelineAndLogsWhichModel) {
  ServerProcess server({"--model", "random-init", "--workers", "1"});
  const auto ports = server.WaitForPorts();
  ASSERT_TRUE(ports.count("rest")) << server.Log();
  EXPECT_NE(server.Log().find("RANDOM-INIT"), std::string::npos) << server.Log();
  httplib::Client http("127.0.0.1", ports.at("rest"));
  http.set_read_timeout(std::chrono::seconds(120));
  const json request = {{"source", {{"scene", BoxScene("src", 5, 0.F)}}},
                        {"reference", {{"scene", BoxScene("ref", 4, 0.7F)}}},
                        {"options", {{"topK", 2}}}};
  auto res = http.Post("/v1/align?timeout=120s", request.dump(), "application/json");
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  ASSERT_EQ(res->status, 200) << res->body;
  const json result = json::parse(res->body);
  ASSERT_TRUE(result.contains("matches")) << res->body;
  EXPECT_EQ(result["matches"].size(), 5U);
  for (const json& m : result["matches"]) {
    ASSERT_EQ(m["candidates"].size(), 2U) << m.dump();
    for (const json& c : m["candidates"]) {
      const int ref_id = c.value("refId", 0);
      EXPECT_GE(ref_id, 1);
      EXPECT_LE(ref_id, 4);
    }
  }
  EXPECT_EQ(server.Terminate(), 0);
}

// --max-priority-depth reaches the queue: with nothing running the jobs, the second small job
// is refused for the small-job lane while a mosaic still fits in the bulk lane's budget.
TEST(ServerProcess, MaxPriorityDepthBoundsSmallJobsAndLeavesTheBulkBudgetToMosaics) {
  ServerProcess server({"--workers", "0", "--max-queue-depth", "5", "--max-priority-depth", "1"});
  const auto ports = server.WaitForPorts();
  ASSERT_TRUE(ports.count("rest")) << server.Log();
  httplib::Client http("127.0.0.1", ports.at("rest"));
  const json pair = {{"source", {{"scene", BoxScene("src", 3, 0.F)}}},
                     {"reference", {{"scene", BoxScene("ref", 3, 0.5F)}}}};
  const std::string align = json{{"spec", {{"align", pair}}}}.dump();
  auto first = http.Post("/v1/jobs", align, "application/json");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->status, 200) << first->body;
  auto second = http.Post("/v1/jobs", align, "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 429) << second->body;
  EXPECT_NE(second->body.find("small-job"), std::string::npos) << second->body;
  const json mosaic = {{"spec",
                        {{"mosaic",
                          {{"scenes", json::array({{{"scene", BoxScene("a", 3, 0.F)}},
                                                   {{"scene", BoxScene("b", 3, 0.5F)}}})}}}}}};
  auto bulk = http.Post("/v1/jobs", mosaic.dump(), "application/json");
  ASSERT_TRUE(bulk);
  EXPECT_EQ(bulk->status, 200) << bulk->body;
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ServerProcess, BadMaxPriorityDepthStopsTheServerWithTheFlagNamed) {
  ServerProcess server({"--workers", "0", "--max-priority-depth", "0"});
  EXPECT_TRUE(server.WaitForPorts().empty());
  EXPECT_NE(server.Log().find("--max-priority-depth must be positive"), std::string::npos)
      << server.Log();
}

TEST(ServerProcess, AnExplicitModelThatDoesNotExistStopsTheServerWithAReason) {
  ServerProcess server({"--model", "/nonexistent/sgaligner.safetensors", "--workers", "1"});
  EXPECT_TRUE(server.WaitForPorts().empty());
  EXPECT_NE(server.Log().find("/nonexistent/sgaligner.safetensors"), std::string::npos)
      << server.Log();
}

}  // namespace
