// What the service costs on top of the method: the same align job on the same pair of scenes,
// (a) as a direct AlignmentPipeline::Align() call, (b) submitted over loopback gRPC to an
// in-process AlignmentServer with the embedded queue and waited for (WaitJob), (c) the same
// over a Redis backend (a redis-server this program starts on a free loopback port and stops),
// and (d) the synchronous Align RPC (also through the queue). The paths are interleaved in one
// run, so load on the machine hits them alike; latency p50/p99 per path. Then throughput:
// bursts of align jobs (all submitted, then all awaited) through each backend with 1 and 2
// worker slots, and the library alone from 1 and 2 threads, round-robin for --rounds rounds;
// the median round, in pairs per second. Workers run in this process over either backend (as
// `sgalign-server --redis URL --workers N` runs them), one thread per job.
//
//   service_benchmark [--model FILE|random-init] [--source F --reference F [--source-id ID
//                     --reference-id ID]] [--iterations N]
//                     [--burst N --rounds N] [--redis-server PATH | --no-redis] [--json FILE]
//
// Without --source/--reference the pair is a synthetic room (tests/support/synthetic_scenes.h)
// with --furniture objects, seed --seed. Figures and the command that made them: docs/service.md.
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "client/lib/alignment_client.h"
#include "service/backend.h"
#include "service/redis/redis_backend.h"
#include "service/server/alignment_server.h"
#include "service/server/served_model.h"
#include "sgalign/io/load_any.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  ::close(fd);
  return port;
}

// A redis-server of our own on a free loopback port, no persistence, stopped by its pid (and
// killed with this process should it die first).
class RedisServerProcess {
 public:
  static StatusOr<std::unique_ptr<RedisServerProcess>> Start(const std::string& binary) {
    const int port = FreeLoopbackPort();
    if (port == 0) return IoError("no free loopback port");
    const std::string dir =
        (fs::temp_directory_path() / fmt::format("sgalign-service-bench-redis-{}", ::getpid()))
            .string();
    fs::create_directories(dir);
    const pid_t pid = ::fork();
    if (pid < 0) return IoError("fork failed");
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int null_fd = ::open("/dev/null", O_WRONLY);
      ::dup2(null_fd, 1);
      ::dup2(null_fd, 2);
      const std::string port_text = std::to_string(port);
      ::execlp(binary.c_str(), binary.c_str(), "--port", port_text.c_str(), "--bind", "127.0.0.1",
               "--save", "", "--appendonly", "no", "--dir", dir.c_str(), "--loglevel", "warning",
               static_cast<char*>(nullptr));
      ::_exit(127);
    }
    return std::unique_ptr<RedisServerProcess>(new RedisServerProcess(pid, port, dir));
  }
  ~RedisServerProcess() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string url() const { return fmt::format("redis://127.0.0.1:{}/0", port_); }

 private:
  RedisServerProcess(pid_t pid, int port, std::string dir)
      : pid_(pid), port_(port), dir_(std::move(dir)) {}
  pid_t pid_;
  int port_;
  std::string dir_;
};

// An AlignmentServer on a free loopback gRPC port over `backend`, with its client.
struct ServiceUnderTest {
  std::unique_ptr<service::AlignmentServer> server;
  std::unique_ptr<client::AlignmentClient> client;
  std::string src_ref;
  std::string ref_ref;
};

StatusOr<ServiceUnderTest> StartService(service::ServiceBackend& backend,
                                        const AlignmentPipeline& pipeline, int workers,
                                        const SceneGraph& source, const SceneGraph& reference) {
  service::AlignmentServerOptions options;
  options.grpc = {"127.0.0.1", 0};
  options.rest.reset();
  options.worker_slots = workers;
  options.worker.parallel_tasks = workers;
  ServiceUnderTest s;
  s.server = std::make_unique<service::AlignmentServer>(backend, &pipeline, std::move(options));
  SGALIGN_RETURN_IF_ERROR(s.server->Start());
  client::ClientOptions client_options;
  client_options.server = fmt::format("127.0.0.1:{}", s.server->grpc_port());
  client_options.call_timeout = std::chrono::seconds(600);
  SGALIGN_ASSIGN_OR_RETURN(s.client, client::AlignmentClient::Connect(client_options));
  SGALIGN_ASSIGN_OR_RETURN(const v1::UploadSceneResponse up_src, s.client->UploadScene(source));
  SGALIGN_ASSIGN_OR_RETURN(const v1::UploadSceneResponse up_ref, s.client->UploadScene(reference));
  s.src_ref = up_src.scene_ref();
  s.ref_ref = up_ref.scene_ref();
  return s;
}

v1::JobSpec AlignJobSpec(const ServiceUnderTest& s, const v1::AlignOptions& options) {
  return client::AlignSpec(client::SceneByRef(s.src_ref), client::SceneByRef(s.ref_ref), options);
}

StatusOr<v1::Job> WaitTerminal(client::AlignmentClient& c, const std::string& id) {
  for (;;) {
    SGALIGN_ASSIGN_OR_RETURN(v1::Job job, c.WaitJob(id, std::chrono::seconds(60)));
    if (job.state() >= v1::JOB_STATE_SUCCEEDED) {
      if (job.state() != v1::JOB_STATE_SUCCEEDED) {
        return Internal("job {} ended {}: {}", id, v1::JobState_Name(job.state()),
                        job.error().message());
      }
      return job;
    }
  }
}

// One align job: submit, wait until it has succeeded. Milliseconds, client side.
StatusOr<double> TimeJob(ServiceUnderTest& s, const v1::AlignOptions& options) {
  const auto start = Clock::now();
  SGALIGN_ASSIGN_OR_RETURN(const v1::Job submitted, s.client->Submit(AlignJobSpec(s, options)));
  SGALIGN_RETURN_IF_ERROR(WaitTerminal(*s.client, submitted.job_id()).status());
  return Ms(Clock::now() - start);
}

StatusOr<double> TimeSyncAlign(ServiceUnderTest& s, const v1::AlignOptions& options) {
  v1::AlignJob job;
  *job.mutable_source() = client::SceneByRef(s.src_ref);
  *job.mutable_reference() = client::SceneByRef(s.ref_ref);
  *job.mutable_options() = options;
  const auto start = Clock::now();
  SGALIGN_RETURN_IF_ERROR(s.client->Align(job, std::chrono::seconds(120)).status());
  return Ms(Clock::now() - start);
}

// `jobs` align jobs submitted at once, then all waited for: pairs per second.
StatusOr<double> Burst(ServiceUnderTest& s, int jobs, const v1::AlignOptions& options) {
  const auto start = Clock::now();
  std::vector<std::string> ids;
  for (int i = 0; i < jobs; ++i) {
    SGALIGN_ASSIGN_OR_RETURN(const v1::Job submitted, s.client->Submit(AlignJobSpec(s, options)));
    ids.push_back(submitted.job_id());
  }
  for (const std::string& id : ids) SGALIGN_RETURN_IF_ERROR(WaitTerminal(*s.client, id).status());
  return jobs / std::chrono::duration<double>(Clock::now() - start).count();
}

struct Args {
  std::string model;
  std::string vocab;
  std::string source;
  std::string reference;
  std::string source_id;  // which scene of a file holding several
  std::string reference_id;
  int furniture = 30;
  std::uint64_t seed = 1;
  int iterations = 100;
  int warmup = 5;
  int burst = 40;
  int rounds = 5;
  int top_k = 2;
  bool no_refine = false;  // AlignOptions.refine = false on every path
  std::string redis_server = "redis-server";
  bool no_redis = false;
  std::string json;
};

// The one scene of `file`, or the one named `id` among several.
StatusOr<SceneGraph> LoadScene(const std::string& file, const std::string& id) {
  SGALIGN_ASSIGN_OR_RETURN(LoadedInput input, LoadAnyInput(file));
  for (SceneGraph& scene : input.scenes) {
    if (id.empty() ? input.scenes.size() == 1 : scene.scene_id == id) return std::move(scene);
  }
  return InvalidArgument(
      "{} holds {} scenes; name one that it holds (--source-id, "
      "--reference-id), got \"{}\"",
      file, input.scenes.size(), id);
}

StatusOr<std::pair<SceneGraph, SceneGraph>> LoadPair(const Args& a) {
  if (a.source.empty() != a.reference.empty()) {
    return InvalidArgument("--source and --reference go together");
  }
  if (!a.source.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(SceneGraph src, LoadScene(a.source, a.source_id));
    SGALIGN_ASSIGN_OR_RETURN(SceneGraph ref, LoadScene(a.reference, a.reference_id));
    return std::pair{std::move(src), std::move(ref)};
  }
  SyntheticRoomConfig room;
  room.furniture = a.furniture;
  room.seed = a.seed;
  SyntheticPairConfig pair;
  pair.seed = a.seed + 1;
  SyntheticPair made = MakeSyntheticPair(MakeSyntheticRoom(room), room.width, pair);
  return std::pair{std::move(made.source), std::move(made.reference)};
}

struct LatencyRow {
  std::string path;
  std::vector<double> ms;
};

int Run(const Args& a) {
  auto pair = LoadPair(a);
  if (!pair.ok()) {
    std::cerr << "service_benchmark: " << pair.status().ToString() << "\n";
    return 1;
  }
  const auto& [source, reference] = *pair;
  service::ModelSelection selection;
  selection.model = a.model;
  selection.vocab = a.vocab;
  selection.search_dirs = service::DefaultModelDirs();
  auto served = service::LoadServedModel(selection, PipelineConfig{});
  if (!served.ok()) {
    std::cerr << "service_benchmark: model: " << served.status().ToString() << "\n";
    return 1;
  }
  const AlignmentPipeline& pipeline = *served->pipeline;
  fmt::print("model: {}\n", served->Describe());
  fmt::print("pair: {} ({} objects) -> {} ({} objects); top_k {}; refine {}\n", source.scene_id,
             source.objects.size(), reference.scene_id, reference.objects.size(), a.top_k,
             !a.no_refine);
  fmt::print("machine: {} hardware threads\n", std::thread::hardware_concurrency());

  std::unique_ptr<RedisServerProcess> redis_process;
  std::optional<service::ServiceBackend> redis_backend;
  if (!a.no_redis) {
    auto started = RedisServerProcess::Start(a.redis_server);
    if (!started.ok()) {
      std::cerr << "service_benchmark: redis-server: " << started.status().ToString() << "\n";
      return 1;
    }
    redis_process = std::move(started).value();
    redis::RedisBackendOptions options;
    auto backend = redis::CreateRedisBackendFromUrl(redis_process->url(), options);
    if (!backend.ok()) {
      std::cerr << "service_benchmark: redis backend: " << backend.status().ToString() << "\n";
      return 1;
    }
    redis_backend = std::move(backend).value();
    fmt::print("redis: {} (started by this program, no persistence)\n", redis_process->url());
  }

  AlignOptions direct_options;
  direct_options.top_k = a.top_k;
  direct_options.refine = !a.no_refine;
  v1::AlignOptions job_options;
  job_options.set_top_k(a.top_k);
  job_options.set_refine(!a.no_refine);
  nlohmann::json report;
  report["model_random_init"] = served->random_init;
  report["source_objects"] = source.objects.size();
  report["reference_objects"] = reference.objects.size();
  report["iterations"] = a.iterations;

  // Latency: one worker slot per service, paths interleaved.
  {
    service::ServiceBackend embedded_backend = service::NewEmbeddedBackend();
    auto embedded = StartService(embedded_backend, pipeline, 1, source, reference);
    if (!embedded.ok()) {
      std::cerr << "service_benchmark: embedded: " << embedded.status().ToString() << "\n";
      return 1;
    }
    std::optional<ServiceUnderTest> over_redis;
    if (redis_backend) {
      auto started = StartService(*redis_backend, pipeline, 1, source, reference);
      if (!started.ok()) {
        std::cerr << "service_benchmark: redis: " << started.status().ToString() << "\n";
        return 1;
      }
      over_redis = std::move(started).value();
    }
    std::vector<LatencyRow> rows = {{"direct AlignmentPipeline::Align", {}},
                                    {"gRPC SubmitJob+WaitJob, embedded queue", {}},
                                    {"gRPC Align (sync), embedded queue", {}}};
    if (over_redis) {
      rows.push_back({"gRPC SubmitJob+WaitJob, Redis", {}});
      rows.push_back({"gRPC Align (sync), Redis", {}});
    }
    for (int i = -a.warmup; i < a.iterations; ++i) {
      std::vector<StatusOr<double>> t;
      const auto start = Clock::now();
      const auto direct = pipeline.Align(source, reference, direct_options);
      t.emplace_back(direct.ok() ? StatusOr<double>(Ms(Clock::now() - start))
                                 : StatusOr<double>(direct.status()));
      t.push_back(TimeJob(*embedded, job_options));
      t.push_back(TimeSyncAlign(*embedded, job_options));
      if (over_redis) {
        t.push_back(TimeJob(*over_redis, job_options));
        t.push_back(TimeSyncAlign(*over_redis, job_options));
      }
      for (std::size_t r = 0; r < rows.size(); ++r) {
        if (!t[r].ok()) {
          std::cerr << "service_benchmark: " << rows[r].path << ": " << t[r].status().ToString()
                    << "\n";
          return 1;
        }
        if (i >= 0) rows[r].ms.push_back(*t[r]);
      }
    }
    const double direct_p50 = Percentile(rows[0].ms, 0.5);
    fmt::print("\nalign latency, {} interleaved iterations (after {} warm-up), ms:\n", a.iterations,
               a.warmup);
    fmt::print("{:<42} {:>8} {:>8} {:>8} {:>14}\n", "path", "p50", "p99", "mean", "p50 - direct");
    for (const LatencyRow& row : rows) {
      double mean = 0;
      for (double v : row.ms) mean += v / static_cast<double>(row.ms.size());
      const double p50 = Percentile(row.ms, 0.5);
      const double p99 = Percentile(row.ms, 0.99);
      fmt::print("{:<42} {:>8.2f} {:>8.2f} {:>8.2f} {:>14.2f}\n", row.path, p50, p99, mean,
                 p50 - direct_p50);
      report["latency_ms"][row.path] = {{"p50", p50}, {"p99", p99}, {"mean", mean}};
    }
    embedded->server->Shutdown(std::chrono::milliseconds(200));
    if (over_redis) over_redis->server->Shutdown(std::chrono::milliseconds(200));
  }

  // Throughput: bursts of jobs, all submitted, then all awaited, through each configuration in
  // turn, --rounds times round-robin (so that the machine's load hits them alike); the median
  // round per configuration. Each configuration has its own backend (the Redis ones their own
  // key prefix), so no worker takes another configuration's jobs.
  struct ThroughputConfig {
    std::string backend;
    int workers = 1;
    std::unique_ptr<service::ServiceBackend> owned;  // at a stable address: the server keeps it
    std::optional<ServiceUnderTest> service;
    std::vector<double> rates;
  };
  std::vector<ThroughputConfig> configs;
  for (const bool use_redis : {false, true}) {
    if (use_redis && !redis_process) continue;
    for (const int workers : {1, 2}) {
      ThroughputConfig c;
      c.backend = use_redis ? "redis" : "embedded";
      c.workers = workers;
      if (use_redis) {
        redis::RedisBackendOptions options;
        options.redis.key_prefix = fmt::format("sgalign-bench-w{}:", workers);
        auto backend = redis::CreateRedisBackendFromUrl(redis_process->url(), options);
        if (!backend.ok()) {
          std::cerr << "service_benchmark: " << backend.status().ToString() << "\n";
          return 1;
        }
        c.owned = std::make_unique<service::ServiceBackend>(std::move(backend).value());
      } else {
        c.owned = std::make_unique<service::ServiceBackend>(service::NewEmbeddedBackend());
      }
      auto started = StartService(*c.owned, pipeline, workers, source, reference);
      if (!started.ok()) {
        std::cerr << "service_benchmark: " << started.status().ToString() << "\n";
        return 1;
      }
      c.service = std::move(started).value();
      if (auto warm = Burst(*c.service, std::max(2, a.burst / 10), job_options); !warm.ok()) {
        std::cerr << "service_benchmark: warm-up: " << warm.status().ToString() << "\n";
        return 1;
      }
      configs.push_back(std::move(c));
    }
  }
  // The library alone, from 1 and 2 threads (each thread a share of the burst).
  auto direct_burst = [&](int threads) {
    const auto start = Clock::now();
    std::vector<std::thread> pool;
    std::atomic<bool> ok{true};
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        for (int i = t; i < a.burst; i += threads) {
          if (!pipeline.Align(source, reference, direct_options).ok()) ok = false;
        }
      });
    }
    for (std::thread& th : pool) th.join();
    return ok ? a.burst / std::chrono::duration<double>(Clock::now() - start).count() : 0.0;
  };
  std::vector<double> direct_rates[2];
  for (int round = 0; round < a.rounds; ++round) {
    for (int threads : {1, 2}) direct_rates[threads - 1].push_back(direct_burst(threads));
    for (ThroughputConfig& c : configs) {
      auto rate = Burst(*c.service, a.burst, job_options);
      if (!rate.ok()) {
        std::cerr << "service_benchmark: burst: " << rate.status().ToString() << "\n";
        return 1;
      }
      c.rates.push_back(*rate);
    }
  }
  fmt::print("\nthroughput, {} rounds of bursts of {} align jobs, pairs/s (median, min-max):\n",
             a.rounds, a.burst);
  fmt::print("{:<26} {:>8} {:>10} {:>18}\n", "path", "workers", "median", "min-max");
  auto row = [&](const std::string& name, int workers, const std::vector<double>& rates) {
    const double median = Percentile(rates, 0.5);
    const auto [lo, hi] = std::minmax_element(rates.begin(), rates.end());
    fmt::print("{:<26} {:>8} {:>10.2f} {:>18}\n", name, workers, median,
               fmt::format("{:.2f}-{:.2f}", *lo, *hi));
    report["throughput_pairs_per_s"][name][std::to_string(workers)] = median;
  };
  row("direct (library threads)", 1, direct_rates[0]);
  row("direct (library threads)", 2, direct_rates[1]);
  for (const ThroughputConfig& c : configs) row(c.backend, c.workers, c.rates);
  for (ThroughputConfig& c : configs) c.service->server->Shutdown(std::chrono::milliseconds(200));
  if (!a.json.empty()) std::ofstream(a.json) << report.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace sgalign::bench

int main(int argc, char** argv) {
  CLI::App app{"service_benchmark: align through the service vs the direct library call"};
  sgalign::bench::Args a;
  app.add_option("--model", a.model, "model file, or random-init; empty: the shipped model");
  app.add_option("--vocab", a.vocab, "its attribute vocabulary (default: next to the model)");
  app.add_option("--source", a.source, "source scene file (default: a synthetic pair)");
  app.add_option("--reference", a.reference, "reference scene file");
  app.add_option("--source-id", a.source_id, "the source scene's id in a file of several");
  app.add_option("--reference-id", a.reference_id, "the reference scene's id in its file");
  app.add_option("--furniture", a.furniture, "objects of the synthetic room")
      ->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the synthetic room")->capture_default_str();
  app.add_option("--iterations", a.iterations, "latency samples per path")->capture_default_str();
  app.add_option("--warmup", a.warmup, "iterations not counted")->capture_default_str();
  app.add_option("--burst", a.burst, "jobs per throughput burst")->capture_default_str();
  app.add_option("--rounds", a.rounds, "throughput rounds (median reported)")
      ->capture_default_str();
  app.add_option("--top-k", a.top_k, "candidates per node")->capture_default_str();
  app.add_flag("--no-refine", a.no_refine,
               "align without the pose search (AlignOptions.refine = false)");
  app.add_option("--redis-server", a.redis_server, "redis-server binary")->capture_default_str();
  app.add_flag("--no-redis", a.no_redis, "skip the Redis backend");
  app.add_option("--json", a.json, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  std::signal(SIGPIPE, SIG_IGN);
  return sgalign::bench::Run(a);
}
