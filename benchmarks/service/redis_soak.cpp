// A soak of the Redis backend under process kills (docs/reliability.md, "Soak"): the real
// binaries (`sgalign-server --workers 0` and `sgalign-worker` processes) over a real redis-server
// with the shipped persistence settings, started by soak_fleet.h on free loopback ports.
//
//   Phase 1: --jobs jobs (align, overlap and register jobs, and --mosaics small mosaics of
//            --mosaic-scenes scenes; synthetic scenes uploaded once) are submitted while a worker
//            is SIGKILLed, and started again, --worker-kills times at random moments (each one
//            waits up to 2 s for its victim to hold a task), and --worker-freezes times a worker
//            holding a task is SIGSTOPped past the visibility timeout and then resumed (its task
//            runs elsewhere meanwhile, and its late result must be refused); then every
//            accepted job must end.
//   Phase 2: --storm-clients clients submit concurrently (every submit under its own
//            idempotency key, retried on UNAVAILABLE and DEADLINE_EXCEEDED as a client would)
//            while redis-server is SIGKILLed --redis-kills times and started again from its data
//            dir; then every accepted job must end.
//   Throughout, a reader polls the accepted jobs and remembers the first terminal state it read
//   of each; the final read of every job must agree with it.
//
// Report: acknowledged (the API answered OK with a job id), stored (job records in Redis),
// terminal, lost (acknowledged, and missing or never terminal), stored twice (records whose
// `finishes` counter, kept by the result-store script, is above 1: redis_store_lua.h
// kFinishJob), changed after seen (a terminal job read again with another state, error, result
// or end time). Exit status 0 when lost, stored twice and changed after seen are all 0 and every
// accepted job ended within --time-limit-s; 1 otherwise.
//
//   redis_soak [--jobs 300] [--mosaics 6] [--worker-kills 100] [--worker-freezes 10]
//              [--storm-clients 8]
//              [--redis-kills 10] [--time-limit-s 1800] [--seed 1] [--logs DIR] [--model FILE]
//
// Not a test (ctest does not run it): the figures and the command that made them are in
// docs/reliability.md.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "benchmarks/service/soak_fleet.h"
#include "client/lib/alignment_client.h"
#include "service/job_record.h"
#include "service/redis/redis_keys.h"
#include "tests/support/synthetic_scenes.h"

#ifndef SGALIGN_SERVER_BINARY
#define SGALIGN_SERVER_BINARY "sgalign-server"
#endif
#ifndef SGALIGN_WORKER_BINARY
#define SGALIGN_WORKER_BINARY "sgalign-worker"
#endif

namespace sgalign::bench {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Args {
  int jobs = 300;
  int mosaics = 6;
  int mosaic_scenes = 4;
  int worker_kills = 100;
  int worker_freezes = 10;
  int kill_min_ms = 100;
  int kill_max_ms = 800;
  int storm_clients = 8;
  int storm_jobs = 2000;  // a cap; the storm ends with the last Redis restart
  int storm_pause_ms = 500;
  int redis_kills = 10;
  int redis_up_min_ms = 2000;
  int redis_up_max_ms = 4000;
  int redis_down_min_ms = 200;
  int redis_down_max_ms = 1000;
  int workers = 2;
  int worker_concurrency = 1;
  int visibility_timeout_s = 3;
  int heartbeat_s = 1;
  int time_limit_s = 1800;
  std::uint64_t seed = 1;
  std::string model;
  std::string logs;
  std::string worker_log_level = "info";
  std::string server_binary = SGALIGN_SERVER_BINARY;
  std::string worker_binary = SGALIGN_WORKER_BINARY;
};

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The machine, as a report should name it.
std::string MachineLine() {
  std::string os = "unknown OS";
  std::ifstream release("/etc/os-release");
  for (std::string line; std::getline(release, line);) {
    if (line.rfind("PRETTY_NAME=", 0) == 0) {
      os = line.substr(12);
      os.erase(std::remove(os.begin(), os.end(), '"'), os.end());
    }
  }
  std::string cpu = "unknown CPU";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  std::string load;
  std::ifstream("/proc/loadavg") >> load;
  return fmt::format("{}, {} cores ({}), load average {} at the start", os,
                     std::thread::hardware_concurrency(), cpu, load);
}

// ---------------------------------------------------------------------------------------------
// The workload: job specs on scenes uploaded once.

class Workload {
 public:
  // Uploads the scenes: `pairs` overlapping pairs cut from one synthetic room, and
  // `mosaic_sets` sets of `mosaic_scenes` sub-scenes of it.
  static StatusOr<Workload> Upload(client::AlignmentClient& client, int pairs, int mosaic_sets,
                                   int mosaic_scenes) {
    SyntheticRoomConfig room;
    room.furniture = 10;
    room.density = 80.F;
    const SceneGraph room_scene = MakeSyntheticRoom(room);
    // Object points only (no full scan cloud), so that a job costs a fraction of a second.
    const auto upload = [&](SceneGraph scene) -> StatusOr<v1::SceneInput> {
      scene.scan_cloud.reset();
      SGALIGN_ASSIGN_OR_RETURN(v1::UploadSceneResponse response, client.UploadScene(scene));
      return client::SceneByRef(response.scene_ref());
    };
    Workload w;
    for (int p = 0; p < pairs; ++p) {
      SyntheticPairConfig config;
      config.seed = 10 + static_cast<std::uint64_t>(p);
      const SyntheticPair pair = MakeSyntheticPair(room_scene, room.width, config);
      SGALIGN_ASSIGN_OR_RETURN(v1::SceneInput source, upload(pair.source));
      SGALIGN_ASSIGN_OR_RETURN(v1::SceneInput reference, upload(pair.reference));
      w.pairs_.emplace_back(std::move(source), std::move(reference));
    }
    for (int m = 0; m < mosaic_sets; ++m) {
      std::vector<v1::SceneInput> scenes;
      for (int s = 0; s < mosaic_scenes; ++s) {
        SyntheticPairConfig config;
        config.seed = 100 + static_cast<std::uint64_t>(m * mosaic_scenes + s);
        SGALIGN_ASSIGN_OR_RETURN(v1::SceneInput scene,
                                 upload(MakeSyntheticPair(room_scene, room.width, config).source));
        scenes.push_back(std::move(scene));
      }
      w.mosaics_.push_back(std::move(scenes));
    }
    // Without the full-cloud fallback registration stays on the node matches (seconds less on
    // these synthetic pairs); the soak is about the queue, not the method.
    w.register_options_.set_full_cloud_fallback(false);
    *w.mosaic_options_.mutable_registration() = w.register_options_;
    return w;
  }

  // The n-th job: every `mosaic_every`-th a mosaic (none when 0), the others align, overlap and
  // register in turn. `kind` names it.
  v1::JobSpec Spec(int n, int mosaic_every, std::string* kind) const {
    if (mosaic_every > 0 && n % mosaic_every == mosaic_every / 2 && !mosaics_.empty()) {
      *kind = "mosaic";
      return client::MosaicSpec(
          mosaics_[static_cast<std::size_t>(n / mosaic_every) % mosaics_.size()]);
    }
    const auto& [source, reference] = pairs_[static_cast<std::size_t>(n) % pairs_.size()];
    switch (n % 3) {
      case 0:
        *kind = "align";
        return client::AlignSpec(source, reference);
      case 1:
        *kind = "overlap";
        return client::OverlapSpec(source, reference);
      default:
        *kind = "register";
        return client::RegisterSpec(source, reference, register_options_);
    }
  }

 private:
  std::vector<std::pair<v1::SceneInput, v1::SceneInput>> pairs_;
  std::vector<std::vector<v1::SceneInput>> mosaics_;
  v1::RegisterOptions register_options_;
  v1::MosaicOptions mosaic_options_;
};

// ---------------------------------------------------------------------------------------------
// What the clients know: the acknowledged jobs and the first terminal state read of each.

class Ledger {
 public:
  struct Entry {
    std::string job_id;
    std::string kind;
    int phase = 0;
  };

  void Add(Entry entry) {
    std::lock_guard lock(mu_);
    entries_.push_back(std::move(entry));
  }

  std::vector<Entry> Entries() const {
    std::lock_guard lock(mu_);
    return entries_;
  }

  std::string IdAt(std::size_t i) const {
    std::lock_guard lock(mu_);
    return entries_.empty() ? std::string() : entries_[i % entries_.size()].job_id;
  }

  // A read of a job: the first terminal read is remembered, every later one must agree with it
  // (state, error code, result bytes, end time); one that does not is counted.
  void Observe(const v1::Job& job) {
    if (job.state() != v1::JOB_STATE_SUCCEEDED && job.state() != v1::JOB_STATE_FAILED &&
        job.state() != v1::JOB_STATE_CANCELLED) {
      std::lock_guard lock(mu_);
      if (seen_.contains(job.job_id())) changed_.insert(job.job_id());  // terminal, then not
      return;
    }
    const Seen now{job.state(), job.error().code(),
                   std::hash<std::string>{}(job.result().SerializeAsString()),
                   job.end_time().seconds(), job.end_time().nanos()};
    std::lock_guard lock(mu_);
    auto [it, first] = seen_.emplace(job.job_id(), now);
    if (!first && !(it->second == now)) changed_.insert(job.job_id());
  }

  std::set<std::string> Changed() const {
    std::lock_guard lock(mu_);
    return changed_;
  }

 private:
  struct Seen {
    int state = 0;
    int error_code = 0;
    std::size_t result_hash = 0;
    std::int64_t end_seconds = 0;
    std::int32_t end_nanos = 0;
    bool operator==(const Seen&) const = default;
  };

  mutable std::mutex mu_;
  std::vector<Entry> entries_;
  std::unordered_map<std::string, Seen> seen_;
  std::set<std::string> changed_;
};

// Submit answers of one phase.
struct SubmitTally {
  std::atomic<int> submits{0};  // logical submits (one idempotency key each)
  std::atomic<int> acked{0};    // answered OK with a job id
  std::atomic<int> retries{0};  // tries after the first
  std::mutex mu;
  std::map<std::string, int> gave_up;  // last code of submits never acknowledged
};

bool ClientRetries(StatusCode code) {
  return code == StatusCode::kUnavailable || code == StatusCode::kDeadlineExceeded ||
         code == StatusCode::kResourceExhausted || code == StatusCode::kAborted;
}

// Submits the n-th job of `phase` under its own idempotency key, retrying as a client would (up
// to 6 tries, backoff 200 ms doubling). Acknowledged jobs go into the ledger.
void SubmitJob(client::AlignmentClient& client, const Workload& workload, int phase, int n,
               int mosaic_every, Ledger& ledger, SubmitTally& tally) {
  std::string kind;
  const v1::JobSpec spec = workload.Spec(n, mosaic_every, &kind);
  client::SubmitOptions options;
  options.idempotency_key = fmt::format("soak-{}-{}", phase, n);
  ++tally.submits;
  Status last;
  for (int attempt = 0; attempt < 6; ++attempt) {
    if (attempt > 0) {
      ++tally.retries;
      std::this_thread::sleep_for(milliseconds(200 << (attempt - 1)));
    }
    auto job = client.Submit(spec, options);
    if (job.ok()) {
      ++tally.acked;
      ledger.Add({job->job_id(), kind, phase});
      return;
    }
    last = job.status();
    if (!ClientRetries(last.code())) break;
  }
  std::lock_guard lock(tally.mu);
  ++tally.gave_up[std::string(StatusCodeName(last.code()))];
}

// Reads the acknowledged jobs in turn (about 50 a second) until `stop`, feeding the ledger.
void ReadJobs(client::AlignmentClient& client, Ledger& ledger, const std::atomic<bool>& stop) {
  for (std::size_t i = 0; !stop.load(); ++i) {
    const std::string id = ledger.IdAt(i);
    if (!id.empty()) {
      auto job = client.GetJob(id);
      if (job.ok()) ledger.Observe(*job);
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
}

// ---------------------------------------------------------------------------------------------
// Waiting and the final audit, from the records in Redis.

bool IsTerminalState(const std::string& state) {
  return state == "3" || state == "4" || state == "5";  // service/job_record.h
}

// Workers that exited by themselves (none should): each one is printed when it is found and
// started again.
class WorkerExits {
 public:
  explicit WorkerExits(Clock::time_point start) : start_(start) {}
  Status Supervise(SoakFleet& fleet) {
    SGALIGN_ASSIGN_OR_RETURN(const std::vector<std::string> exits, fleet.Supervise());
    for (const std::string& exit : exits) {
      fmt::print("  at {:.1f} s: {}; started again\n", SecondsSince(start_), exit);
    }
    count_ += static_cast<int>(exits.size());
    return Status::Ok();
  }
  int count() const { return count_; }

 private:
  Clock::time_point start_;
  int count_ = 0;
};

// Waits until every acknowledged job is terminal (or its record is gone, which the audit counts
// as lost), restarting workers that exit by themselves. False at `deadline`.
StatusOr<bool> WaitUntilAllEnded(SoakFleet& fleet, const Ledger& ledger, Clock::time_point deadline,
                                 WorkerExits* worker_exits) {
  const redis::RedisKeys keys(fleet.connection().config().key_prefix);
  std::set<std::string> open;
  for (const Ledger::Entry& e : ledger.Entries()) open.insert(e.job_id);
  while (!open.empty()) {
    for (auto it = open.begin(); it != open.end();) {
      auto state = fleet.connection().Call({"HGET", keys.Job(*it), "state"});
      if (state.ok() && (state->is_nil() || IsTerminalState(state->AsString().value_or("")))) {
        it = open.erase(it);
      } else {
        ++it;
      }
    }
    if (open.empty()) break;
    if (Clock::now() > deadline) return false;
    SGALIGN_RETURN_IF_ERROR(worker_exits->Supervise(fleet));
    std::this_thread::sleep_for(milliseconds(500));
  }
  return true;
}

struct StoredJob {
  int kind = 0;  // service::JobKind
  std::string state;
  std::int64_t start_us = 0;
  std::int64_t end_us = 0;
  std::int64_t finishes = 0;
  std::int64_t late_finishes = 0;
  std::int64_t attempts = 0;
};

// Every job record in Redis (SCAN of `P job:*`, the parts hashes left out).
StatusOr<std::map<std::string, StoredJob>> StoredJobs(redis::RedisConnection& connection) {
  const redis::RedisKeys keys(connection.config().key_prefix);
  const std::string prefix = keys.Job("");
  std::map<std::string, StoredJob> jobs;
  std::string cursor = "0";
  do {
    SGALIGN_ASSIGN_OR_RETURN(
        redis::RedisReply page,
        connection.Call({"SCAN", cursor, "MATCH", prefix + "*", "COUNT", "1000"}));
    if (!page.is_array() || page.elements.size() != 2) {
      return Internal("SCAN: unexpected reply {}", page.Describe());
    }
    cursor = page.elements[0].AsString().value_or("0");
    for (const redis::RedisReply& key : page.elements[1].elements) {
      const std::string name = key.AsString().value_or("");
      const std::string id = name.substr(prefix.size());
      if (id.empty() || id.find(':') != std::string::npos) continue;  // job:<id>:parts
      SGALIGN_ASSIGN_OR_RETURN(redis::RedisReply fields,
                               connection.Call({"HMGET", name, "state", "finishes", "late_finishes",
                                                "attempts", "kind", "start_us", "end_us"}));
      if (!fields.is_array() || fields.elements.size() != 7) continue;
      StoredJob job;
      job.state = fields.elements[0].AsString().value_or("");
      job.finishes = fields.elements[1].AsInteger().value_or(0);
      job.late_finishes = fields.elements[2].AsInteger().value_or(0);
      job.attempts = fields.elements[3].AsInteger().value_or(0);
      job.kind = static_cast<int>(fields.elements[4].AsInteger().value_or(0));
      job.start_us = fields.elements[5].AsInteger().value_or(0);
      job.end_us = fields.elements[6].AsInteger().value_or(0);
      jobs.emplace(id, job);
    }
  } while (cursor != "0");
  return jobs;
}

// Tasks left in the queue: entries of both lane streams and their delayed sets; dead letters.
struct QueueLeft {
  std::int64_t tasks = 0;
  std::int64_t dead_letters = 0;
};

StatusOr<QueueLeft> QueueAtTheEnd(redis::RedisConnection& connection) {
  const redis::RedisKeys keys(connection.config().key_prefix);
  QueueLeft left;
  for (const auto& [command, key] :
       std::vector<std::pair<std::string, std::string>>{{"XLEN", keys.Queue()},
                                                        {"XLEN", keys.PriorityQueue()},
                                                        {"ZCARD", keys.QueueDelayed()},
                                                        {"ZCARD", keys.PriorityQueueDelayed()}}) {
    SGALIGN_ASSIGN_OR_RETURN(redis::RedisReply n, connection.Call({command, key}));
    left.tasks += n.AsInteger().value_or(0);
  }
  SGALIGN_ASSIGN_OR_RETURN(redis::RedisReply dead, connection.Call({"XLEN", keys.DeadLetters()}));
  left.dead_letters = dead.AsInteger().value_or(0);
  return left;
}

std::string Counts(const std::map<std::string, int>& counts) {
  if (counts.empty()) return "none";
  std::string line;
  for (const auto& [name, n] : counts)
    line += fmt::format("{}{} {}", line.empty() ? "" : ", ", name, n);
  return line;
}

// Lines of redis-server's log that contain `text`.
int LogLinesWith(const std::filesystem::path& log, const std::string& text) {
  std::ifstream in(log);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find(text) != std::string::npos) ++n;
  }
  return n;
}

// Sleeps for `ms`, checking the processes every 100 ms.
Status SleepSupervised(SoakFleet& fleet, int ms, WorkerExits* worker_exits) {
  const auto until = Clock::now() + milliseconds(ms);
  while (Clock::now() < until) {
    SGALIGN_RETURN_IF_ERROR(worker_exits->Supervise(fleet));
    std::this_thread::sleep_for(std::min<Clock::duration>(milliseconds(100), until - Clock::now()));
  }
  return Status::Ok();
}

// Waits up to 2 s for the worker in `slot` to hold a task; true when it does.
bool WaitUntilHoldingATask(SoakFleet& fleet, int slot) {
  for (const auto until = Clock::now() + std::chrono::seconds(2); Clock::now() < until;) {
    auto held = fleet.TasksHeldBy(slot);
    if (held.ok() && *held > 0) return true;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return false;
}

// ---------------------------------------------------------------------------------------------

int Run(const Args& a) {
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::seconds(a.time_limit_s);
  std::mt19937_64 rng(a.seed);
  const auto uniform = [&rng](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, std::max(lo, hi))(rng);
  };

  std::unique_ptr<testing::TempDir> own_logs;
  std::filesystem::path log_dir = a.logs;
  if (log_dir.empty()) {
    own_logs = std::make_unique<testing::TempDir>();
    log_dir = own_logs->path();
  }
  std::filesystem::create_directories(log_dir);

  SoakFleetOptions fleet_options;
  fleet_options.server_binary = a.server_binary;
  fleet_options.worker_binary = a.worker_binary;
  fleet_options.model = a.model;
  fleet_options.workers = a.workers;
  fleet_options.worker_concurrency = a.worker_concurrency;
  fleet_options.visibility_timeout_s = a.visibility_timeout_s;
  fleet_options.heartbeat_s = a.heartbeat_s;
  fleet_options.log_dir = log_dir;
  fleet_options.worker_log_level = a.worker_log_level;
  auto started = SoakFleet::Start(fleet_options);
  if (!started.ok()) {
    std::cerr << "redis_soak: " << started.status().ToString() << "\n";
    return 1;
  }
  SoakFleet& fleet = **started;
  auto redis_version = fleet.RedisVersion();
  const std::string version =
      redis_version.ok() ? *redis_version : std::string("redis-server (version unknown)");
  std::string memory_args;
  for (const std::string& arg : ShippedRedisMemoryArgs()) memory_args += " " + arg;
  fmt::print("machine: {}\n", MachineLine());
  fmt::print(
      "redis: {} on 127.0.0.1:{}, --appendonly yes --appendfsync everysec --save \"\"{}, data "
      "in a fresh temp dir\n",
      version, fleet.redis().port(), memory_args);
  fmt::print(
      "front end: sgalign-server --workers 0 (gRPC 127.0.0.1:{}); {} sgalign-worker processes, "
      "--concurrency {} --visibility-timeout-s {} --heartbeat-s {} --max-deliveries 5, model {}; "
      "logs in {}\n",
      fleet.grpc_port(), a.workers, a.worker_concurrency, a.visibility_timeout_s, a.heartbeat_s,
      a.model.empty() ? "the shipped one" : a.model, log_dir.string());

  client::ClientOptions client_options;
  client_options.server = fmt::format("127.0.0.1:{}", fleet.grpc_port());
  client_options.call_timeout = milliseconds(60'000);
  auto connected = client::AlignmentClient::Connect(client_options);
  if (!connected.ok()) {
    std::cerr << "redis_soak: " << connected.status().ToString() << "\n";
    return 1;
  }
  client::AlignmentClient& client = **connected;
  const int mosaic_every = a.mosaics > 0 ? std::max(1, a.jobs / a.mosaics) : 0;
  auto uploaded = Workload::Upload(client, 6, std::max(1, std::min(a.mosaics, 3)), a.mosaic_scenes);
  if (!uploaded.ok()) {
    std::cerr << "redis_soak: upload: " << uploaded.status().ToString() << "\n";
    return 1;
  }
  const Workload& workload = *uploaded;

  Ledger ledger;
  std::atomic<bool> stop_reading{false};
  std::thread reader([&] { ReadJobs(client, ledger, stop_reading); });
  WorkerExits worker_exits(start);
  bool in_time = true;
  Status failure;

  // Phase 1: the jobs, and worker SIGKILLs and SIGSTOPs while they run.
  SubmitTally phase1;
  int worker_kills = 0;
  int kills_holding_a_task = 0;
  int worker_freezes = 0;
  int freezes_holding_a_task = 0;
  double phase1_s = 0;
  {
    const auto phase_start = Clock::now();
    std::atomic<int> next{0};
    std::vector<std::thread> submitters;
    for (int t = 0; t < 4; ++t) {
      submitters.emplace_back([&] {
        for (int n = next++; n < a.jobs; n = next++) {
          SubmitJob(client, workload, 1, n, mosaic_every, ledger, phase1);
        }
      });
    }
    while (worker_kills < a.worker_kills && Clock::now() < deadline && failure.ok()) {
      failure = SleepSupervised(fleet, uniform(a.kill_min_ms, a.kill_max_ms), &worker_exits);
      if (!failure.ok()) break;
      const int slot = uniform(0, a.workers - 1);
      if (worker_freezes < a.worker_freezes &&
          worker_kills % std::max(1, a.worker_kills / a.worker_freezes) == 0) {
        // A hung worker: frozen past the visibility timeout, then woken up.
        if (WaitUntilHoldingATask(fleet, slot)) ++freezes_holding_a_task;
        failure = fleet.FreezeWorker(slot);
        ++worker_freezes;
        if (failure.ok()) {
          failure = SleepSupervised(fleet, a.visibility_timeout_s * 1000 + 2000, &worker_exits);
        }
        if (failure.ok()) failure = fleet.ThawWorker(slot);  // its late task may now end
        if (failure.ok()) failure = SleepSupervised(fleet, 2000, &worker_exits);
        if (!failure.ok()) break;
      }
      const bool holding = WaitUntilHoldingATask(fleet, slot);
      failure = fleet.KillAndRestartWorker(slot);
      ++worker_kills;
      if (holding) ++kills_holding_a_task;
    }
    for (std::thread& t : submitters) t.join();
    if (failure.ok()) {
      auto ended = WaitUntilAllEnded(fleet, ledger, deadline, &worker_exits);
      if (!ended.ok()) failure = ended.status();
      in_time = in_time && ended.ok() && *ended;
    }
    phase1_s = SecondsSince(phase_start);
    fmt::print(
        "phase 1: {} submits, {} acknowledged, gave up: {}; {} worker SIGKILLs ({} while the "
        "victim held a task), {} worker SIGSTOPs of {} s ({} holding a task); every acknowledged "
        "job ended {} {:.1f} s after the phase began\n",
        phase1.submits.load(), phase1.acked.load(), Counts(phase1.gave_up), worker_kills,
        kills_holding_a_task, worker_freezes, a.visibility_timeout_s + 2, freezes_holding_a_task,
        in_time ? "by" : "NOT by", phase1_s);
  }

  // Phase 2: a submit storm, and redis-server SIGKILLs under it.
  SubmitTally phase2;
  int redis_kills = 0;
  double phase2_s = 0;
  if (failure.ok()) {
    const auto phase_start = Clock::now();
    std::atomic<int> next{0};
    std::atomic<bool> stop_storm{false};
    std::vector<std::thread> clients;
    for (int c = 0; c < a.storm_clients; ++c) {
      clients.emplace_back([&, c] {
        std::mt19937 pause_rng(static_cast<unsigned>(a.seed) * 1000U + static_cast<unsigned>(c));
        std::uniform_int_distribution<int> pause(a.storm_pause_ms / 2, a.storm_pause_ms * 3 / 2);
        while (!stop_storm.load()) {
          const int n = next++;
          if (n >= a.storm_jobs) break;
          SubmitJob(client, workload, 2, n, mosaic_every, ledger, phase2);
          std::this_thread::sleep_for(milliseconds(pause(pause_rng)));
        }
      });
    }
    while (redis_kills < a.redis_kills && failure.ok()) {
      failure =
          SleepSupervised(fleet, uniform(a.redis_up_min_ms, a.redis_up_max_ms), &worker_exits);
      if (!failure.ok()) break;
      failure = fleet.KillRedis();
      ++redis_kills;
      std::this_thread::sleep_for(milliseconds(uniform(a.redis_down_min_ms, a.redis_down_max_ms)));
      if (failure.ok()) failure = fleet.StartRedisAgain();
    }
    if (failure.ok()) failure = SleepSupervised(fleet, 1000, &worker_exits);
    stop_storm = true;
    for (std::thread& t : clients) t.join();
    const double storm_s = SecondsSince(phase_start);
    if (failure.ok()) {
      auto ended = WaitUntilAllEnded(fleet, ledger, deadline, &worker_exits);
      if (!ended.ok()) failure = ended.status();
      in_time = in_time && ended.ok() && *ended;
    }
    phase2_s = SecondsSince(phase_start);
    fmt::print(
        "phase 2: {} clients submitted for {:.1f} s: {} submits, {} acknowledged, {} retries, "
        "gave up: {}; {} redis-server SIGKILLs; every acknowledged job ended {} {:.1f} s after "
        "the phase began\n",
        a.storm_clients, storm_s, phase2.submits.load(), phase2.acked.load(), phase2.retries.load(),
        Counts(phase2.gave_up), redis_kills, in_time ? "by" : "NOT by", phase2_s);
  }
  stop_reading = true;
  reader.join();
  if (!failure.ok()) {
    std::cerr << "redis_soak: " << failure.ToString() << "\n";
    return 1;
  }

  // The audit: a last read of every acknowledged job, then the records in Redis.
  std::map<std::string, int> outcomes;
  std::map<std::string, int> kinds;
  for (const Ledger::Entry& e : ledger.Entries()) {
    ++kinds[e.kind];
    auto job = client.GetJob(e.job_id);
    if (!job.ok()) {
      ++outcomes["not readable: " + std::string(StatusCodeName(job.status().code()))];
      continue;
    }
    ledger.Observe(*job);
    std::string name = v1::JobState_Name(job->state());
    if (job->state() == v1::JOB_STATE_FAILED) {
      name += fmt::format(" {} ({})", e.kind,
                          StatusCodeName(static_cast<StatusCode>(job->error().code())));
    }
    ++outcomes[name];
  }
  auto stored = StoredJobs(fleet.connection());
  auto queue = QueueAtTheEnd(fleet.connection());
  if (!stored.ok() || !queue.ok()) {
    std::cerr << "redis_soak: reading Redis: "
              << (stored.ok() ? queue.status() : stored.status()).ToString() << "\n";
    return 1;
  }
  int acknowledged = 0;
  int missing = 0;
  int not_terminal = 0;
  std::vector<std::string> lost_ids;
  std::set<std::string> acked_ids;
  for (const Ledger::Entry& e : ledger.Entries()) {
    ++acknowledged;
    acked_ids.insert(e.job_id);
    auto it = stored->find(e.job_id);
    if (it == stored->end()) {
      ++missing;
      lost_ids.push_back(e.job_id);
    } else if (!IsTerminalState(it->second.state)) {
      ++not_terminal;
      lost_ids.push_back(e.job_id);
    }
  }
  int terminal = 0;
  int stored_twice = 0;
  int uncounted = 0;
  int stored_unacknowledged = 0;
  std::int64_t late_finishes = 0;
  int run_again = 0;
  std::vector<std::string> twice_ids;
  std::map<std::string, std::vector<double>> run_s;  // first start to end, by kind
  for (const auto& [id, job] : *stored) {
    if (service::IsValidJobKind(job.kind) && job.start_us > 0 && job.end_us >= job.start_us) {
      run_s[std::string(service::JobKindName(static_cast<service::JobKind>(job.kind)))].push_back(
          static_cast<double>(job.end_us - job.start_us) / 1e6);
    }
    if (!acked_ids.contains(id)) ++stored_unacknowledged;
    if (IsTerminalState(job.state)) {
      ++terminal;
      if (job.finishes == 0) ++uncounted;
    }
    if (job.finishes > 1) {
      ++stored_twice;
      twice_ids.push_back(id);
    }
    late_finishes += job.late_finishes;
    if (job.attempts > 1) ++run_again;
  }
  const std::set<std::string> changed = ledger.Changed();
  const int lost = missing + not_terminal;
  const double wall_s = SecondsSince(start);

  fmt::print("jobs by kind: {}\n", Counts(kinds));
  fmt::print("acknowledged (OK with a job id)   {}\n", acknowledged);
  fmt::print("stored (job records in Redis)     {} ({} of them never acknowledged)\n",
             stored->size(), stored_unacknowledged);
  fmt::print("terminal                          {} ({})\n", terminal, Counts(outcomes));
  fmt::print(
      "lost                              {} (acknowledged but missing {}, not terminal {})\n", lost,
      missing, not_terminal);
  fmt::print(
      "stored twice                      {} (records with finishes > 1; terminal writes refused "
      "as late: {}; terminal records without a counted finish: {})\n",
      stored_twice, late_finishes, uncounted);
  fmt::print("changed after seen                {}\n", changed.size());
  fmt::print("jobs started more than once       {}\n", run_again);
  std::string runs;
  for (auto& [kind, seconds] : run_s) {
    std::sort(seconds.begin(), seconds.end());
    runs +=
        fmt::format("{}{} {:.2f} s", runs.empty() ? "" : ", ", kind, seconds[seconds.size() / 2]);
  }
  fmt::print("median first start to end: {}\n", runs.empty() ? "none" : runs);
  fmt::print(
      "kills: {} worker SIGKILLs ({} while holding a task), {} worker SIGSTOPs past the "
      "visibility timeout ({} holding a task), {} redis-server SIGKILLs; workers that exited by "
      "themselves {}\n",
      worker_kills, kills_holding_a_task, worker_freezes, freezes_holding_a_task, redis_kills,
      worker_exits.count());
  fmt::print("queue at the end: {} tasks left, {} dead letters\n", queue->tasks,
             queue->dead_letters);
  const std::filesystem::path redis_log = fleet.redis().data_dir() / "redis.log";
  fmt::print(
      "redis-server log: {} starts that replayed a truncated AOF tail, {} writes it delayed "
      "behind a slow fsync ('Asynchronous AOF fsync is taking too long')\n",
      LogLinesWith(redis_log, "loaded anyway because aof-load-truncated is enabled"),
      LogLinesWith(redis_log, "Asynchronous AOF fsync is taking too long"));
  for (std::size_t i = 0; i < lost_ids.size() && i < 10; ++i) {
    fmt::print("  lost: {}\n", lost_ids[i]);
  }
  for (std::size_t i = 0; i < twice_ids.size() && i < 10; ++i) {
    fmt::print("  stored twice: {}\n", twice_ids[i]);
  }
  for (const std::string& id : changed) fmt::print("  changed after seen: {}\n", id);
  fmt::print("wall time {:.1f} s (phase 1 {:.1f} s, phase 2 {:.1f} s)\n", wall_s, phase1_s,
             phase2_s);
  const bool pass = in_time && lost == 0 && stored_twice == 0 && changed.empty() && uncounted == 0;
  fmt::print("result: {}\n", pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

}  // namespace
}  // namespace sgalign::bench

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each report line as it is made, also into a file
  sgalign::bench::Args a;
  CLI::App app{"redis_soak: the Redis backend under worker and redis-server SIGKILLs"};
  app.add_option("--jobs", a.jobs, "phase 1: jobs submitted")->check(CLI::Range(1, 100000));
  app.add_option("--mosaics", a.mosaics, "phase 1: of them mosaics")->check(CLI::Range(0, 1000));
  app.add_option("--mosaic-scenes", a.mosaic_scenes, "scenes of a mosaic")
      ->check(CLI::Range(2, 50));
  app.add_option("--worker-kills", a.worker_kills, "phase 1: worker SIGKILLs")
      ->check(CLI::Range(0, 100000));
  app.add_option("--worker-freezes", a.worker_freezes,
                 "phase 1: worker SIGSTOPs past the visibility timeout, then SIGCONT")
      ->check(CLI::Range(0, 100000));
  app.add_option("--kill-min-ms", a.kill_min_ms, "phase 1: shortest pause before a kill")
      ->check(CLI::Range(0, 600000));
  app.add_option("--kill-max-ms", a.kill_max_ms, "phase 1: longest pause before a kill")
      ->check(CLI::Range(0, 600000));
  app.add_option("--storm-clients", a.storm_clients, "phase 2: concurrent submitting clients")
      ->check(CLI::Range(1, 256));
  app.add_option("--storm-jobs", a.storm_jobs, "phase 2: most submits")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--storm-pause-ms", a.storm_pause_ms, "phase 2: mean pause of a client")
      ->check(CLI::Range(0, 60000));
  app.add_option("--redis-kills", a.redis_kills, "phase 2: redis-server SIGKILLs")
      ->check(CLI::Range(0, 10000));
  app.add_option("--redis-up-min-ms", a.redis_up_min_ms, "phase 2: shortest time Redis is up");
  app.add_option("--redis-up-max-ms", a.redis_up_max_ms, "phase 2: longest time Redis is up");
  app.add_option("--redis-down-min-ms", a.redis_down_min_ms, "phase 2: shortest outage");
  app.add_option("--redis-down-max-ms", a.redis_down_max_ms, "phase 2: longest outage");
  app.add_option("--workers", a.workers, "sgalign-worker processes")->check(CLI::Range(1, 64));
  app.add_option("--worker-concurrency", a.worker_concurrency, "--concurrency of each worker")
      ->check(CLI::Range(1, 64));
  app.add_option("--visibility-timeout-s", a.visibility_timeout_s, "the workers' flag")
      ->check(CLI::Range(2, 3600));
  app.add_option("--heartbeat-s", a.heartbeat_s, "the workers' flag")->check(CLI::Range(1, 1800));
  app.add_option("--time-limit-s", a.time_limit_s, "bound on the whole run")
      ->check(CLI::Range(10, 86400));
  app.add_option("--seed", a.seed, "seed of the kill times and pauses");
  app.add_option("--model", a.model, "the workers' --model (default: the shipped model)");
  app.add_option("--worker-log-level", a.worker_log_level, "the workers' --log-level");
  app.add_option("--logs", a.logs, "keep the processes' logs here (default: a temp dir)");
  app.add_option("--server-binary", a.server_binary, "sgalign-server to run");
  app.add_option("--worker-binary", a.worker_binary, "sgalign-worker to run");
  CLI11_PARSE(app, argc, argv);
  if (2 * a.heartbeat_s > a.visibility_timeout_s) {
    std::cerr << "redis_soak: --heartbeat-s must be at most half of --visibility-timeout-s (as "
                 "sgalign-worker requires)\n";
    return 2;
  }
  try {
    return sgalign::bench::Run(a);
  } catch (const std::exception& e) {
    std::cerr << "redis_soak: " << e.what() << "\n";
    return 1;
  }
}
