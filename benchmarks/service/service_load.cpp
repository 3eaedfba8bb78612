// A load check of the front end with the embedded queue, over loopback: an in-process
// AlignmentServer (gRPC and REST on free loopback ports, --max-queue-depth, in-process workers
// running the real pipeline) receives --grpc concurrent SubmitJob calls and --rest concurrent
// POST /v1/jobs (small align jobs on a synthetic pair, tests/support/synthetic_scenes.h), all
// released at once. Checks: every answer is OK, RESOURCE_EXHAUSTED or (REST shedding
// connections, 503) UNAVAILABLE; the accepted job ids are distinct;
// every accepted job reaches a terminal state, and the server counted each completion once
// (sgalign_jobs_completed_total equals the accepted count). Then the latency of a synchronous
// Align, first on the idle server and then while a mosaic of --mosaic-scenes scenes runs:
// p50/p99 and the answers' codes. Bounded: --time-limit-s ends every wait (the report then says
// what did not finish, and the exit status is 1).
//
//   service_load [--grpc 1000] [--rest 1000] [--max-queue-depth 100] [--workers 2]
//                [--mosaic-scenes 200] [--sync-calls 50] [--time-limit-s 900] [--model FILE]
//
// Not a test (ctest does not run it): figures and the command that made them are in
// docs/reliability.md.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <latch>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "client/lib/alignment_client.h"
#include "proto/scene_graph_proto.h"
#include "service/backend.h"
#include "service/server/alignment_server.h"
#include "service/server/served_model.h"
#include "sgalign/v1/sgalign.grpc.pb.h"
#include "tests/support/synthetic_scenes.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Args {
  int grpc = 1000;
  int rest = 1000;
  int max_queue_depth = 100;
  int workers = 2;
  int mosaic_scenes = 200;
  int sync_calls = 50;
  int time_limit_s = 900;
  std::string model;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

// One submit's answer: its gRPC code (REST answers mapped back) and the job id when accepted.
struct Answer {
  int code = -1;
  std::string job_id;
  std::string transport_error;  // REST: why no HTTP answer came
};

int CodeOfHttpStatus(int http) {
  switch (http) {
    case 200:
      return static_cast<int>(grpc::StatusCode::OK);
    case 429:
      return static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED);
    case 503:  // the REST front end shedding connections past its queue limit
      return static_cast<int>(grpc::StatusCode::UNAVAILABLE);
    default:
      return 1000 + http;  // anything else is reported as such
  }
}

std::string CodeName(int code) {
  if (code >= 1000) return fmt::format("HTTP {}", code - 1000);
  if (code < 0) return "no answer";
  return std::string(StatusCodeName(static_cast<StatusCode>(code)));
}

// Sums the samples of `metric` in a Prometheus text exposition.
double SumOfMetric(const std::string& text, const std::string& metric) {
  double sum = 0;
  std::size_t at = 0;
  while ((at = text.find(metric, at)) != std::string::npos) {
    const bool line_start = at == 0 || text[at - 1] == '\n';
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    at = end == std::string::npos ? text.size() : end;
    if (!line_start || line.size() <= metric.size()) continue;
    const char next = line[metric.size()];
    if (next != '{' && next != ' ') continue;
    sum += std::stod(line.substr(line.rfind(' ') + 1));
  }
  return sum;
}

int Run(const Args& a) {
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::seconds(a.time_limit_s);

  service::ModelSelection selection;
  selection.model = a.model;
  selection.search_dirs = service::DefaultModelDirs();
  auto served = service::LoadServedModel(selection, PipelineConfig{});
  if (!served.ok()) {
    std::cerr << "service_load: model: " << served.status().ToString() << "\n";
    return 1;
  }
  service::EmbeddedQueueOptions queue;
  queue.max_depth = a.max_queue_depth;
  service::ServiceBackend backend = service::NewEmbeddedBackend(queue);
  service::AlignmentServerOptions options;
  options.grpc = {"127.0.0.1", 0};
  options.rest = service::ListenAddress{"127.0.0.1", 0};
  options.worker_slots = a.workers;
  options.worker.parallel_tasks = a.workers;
  service::AlignmentServer server(backend, served->pipeline.get(), std::move(options));
  if (Status started = server.Start(); !started.ok()) {
    std::cerr << "service_load: " << started.ToString() << "\n";
    return 1;
  }
  fmt::print(
      "model: {}\nserver: gRPC 127.0.0.1:{}, REST 127.0.0.1:{}, max queue depth {}, {} "
      "worker slots\n",
      served->Describe(), server.grpc_port(), server.rest_port(), a.max_queue_depth, a.workers);

  // The scenes: a small synthetic pair for the align jobs, and the mosaic's sub-scans.
  SyntheticRoomConfig room;
  room.furniture = 12;
  const SceneGraph room_scene = MakeSyntheticRoom(room);
  SyntheticPairConfig pair_config;
  const SyntheticPair pair = MakeSyntheticPair(room_scene, room.width, pair_config);
  auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", server.grpc_port()),
                                     grpc::InsecureChannelCredentials());
  auto stub = v1::SceneAlignment::NewStub(channel);
  const auto upload = [&stub](const SceneGraph& scene) {
    v1::UploadSceneRequest request;
    SceneToProto(scene, request.mutable_scene());
    v1::UploadSceneResponse response;
    grpc::ClientContext context;
    const grpc::Status status = stub->UploadScene(&context, request, &response);
    if (!status.ok()) throw std::runtime_error("upload: " + status.error_message());
    return response.scene_ref();
  };
  const std::string source_ref = upload(pair.source);
  const std::string reference_ref = upload(pair.reference);
  v1::SubmitJobRequest align_request;
  *align_request.mutable_spec() =
      client::AlignSpec(client::SceneByRef(source_ref), client::SceneByRef(reference_ref));
  std::string align_json;
  (void)google::protobuf::util::MessageToJsonString(align_request, &align_json);

  // 1. The storm: every submit released at once.
  std::vector<Answer> answers(static_cast<std::size_t>(a.grpc + a.rest));
  {
    std::latch go(static_cast<std::ptrdiff_t>(answers.size()) + 1);
    std::vector<std::thread> threads;
    threads.reserve(answers.size());
    for (int i = 0; i < a.grpc + a.rest; ++i) {
      threads.emplace_back([&, i] {
        Answer& out = answers[static_cast<std::size_t>(i)];
        if (i < a.grpc) {
          grpc::ClientContext context;
          context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
          v1::Job job;
          go.arrive_and_wait();
          const grpc::Status status = stub->SubmitJob(&context, align_request, &job);
          out.code = static_cast<int>(status.error_code());
          if (status.ok()) out.job_id = job.job_id();
        } else {
          httplib::Client http("127.0.0.1", server.rest_port());
          http.set_read_timeout(std::chrono::seconds(120));
          http.set_connection_timeout(std::chrono::seconds(120));
          go.arrive_and_wait();
          auto reply = http.Post("/v1/jobs", align_json, "application/json");
          if (!reply) {
            out.transport_error = httplib::to_string(reply.error());
            return;
          }
          out.code = CodeOfHttpStatus(reply->status);
          if (reply->status == 200) {
            out.job_id = nlohmann::json::parse(reply->body, nullptr, false).value("jobId", "");
          }
        }
      });
    }
    go.arrive_and_wait();
    for (std::thread& t : threads) t.join();
  }
  const auto storm_end = Clock::now();
  std::map<std::string, int> grpc_codes, rest_codes;
  std::vector<std::string> accepted;
  int unexpected = 0;
  for (std::size_t i = 0; i < answers.size(); ++i) {
    const Answer& answer = answers[i];
    const std::string name = answer.transport_error.empty()
                                 ? CodeName(answer.code)
                                 : "no answer (" + answer.transport_error + ")";
    (static_cast<int>(i) < a.grpc ? grpc_codes : rest_codes)[name]++;
    const bool ok = answer.code == static_cast<int>(grpc::StatusCode::OK);
    const bool overloaded = answer.code == static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED) ||
                            answer.code == static_cast<int>(grpc::StatusCode::UNAVAILABLE);
    if (!ok && !overloaded) ++unexpected;
    if (ok) accepted.push_back(answer.job_id);
  }
  const std::set<std::string> distinct(accepted.begin(), accepted.end());
  const auto print_codes = [](const char* what, const std::map<std::string, int>& codes) {
    std::string line;
    for (const auto& [name, count] : codes) line += fmt::format(" {} {}", name, count);
    fmt::print("{}:{}\n", what, line);
  };
  fmt::print("storm: {} gRPC + {} REST submits released at once, answered in {:.2f} s\n", a.grpc,
             a.rest, std::chrono::duration<double>(storm_end - start).count());
  print_codes("  gRPC answers", grpc_codes);
  print_codes("  REST answers", rest_codes);
  fmt::print(
      "  accepted {} (distinct ids {}), answers other than OK/RESOURCE_EXHAUSTED/UNAVAILABLE "
      "{}\n",
      accepted.size(), distinct.size(), unexpected);

  // 2. Every accepted job reaches a terminal state.
  std::map<std::string, int> final_states;
  int unfinished = 0;
  for (const std::string& id : accepted) {
    v1::Job job;
    while (true) {
      grpc::ClientContext context;
      v1::WaitJobRequest wait;
      wait.set_job_id(id);
      wait.mutable_timeout()->set_seconds(10);
      if (!stub->WaitJob(&context, wait, &job).ok()) break;
      if (job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
          job.state() == v1::JOB_STATE_CANCELLED || Clock::now() > deadline) {
        break;
      }
    }
    final_states[v1::JobState_Name(job.state())]++;
    if (job.state() != v1::JOB_STATE_SUCCEEDED && job.state() != v1::JOB_STATE_FAILED &&
        job.state() != v1::JOB_STATE_CANCELLED) {
      ++unfinished;
    }
  }
  // The worker counts a completion just after it stores the job's terminal state, so the last
  // count may trail the last WaitJob by a moment: read it again for up to 5 s.
  httplib::Client http("127.0.0.1", server.rest_port());
  double completed = -1;
  for (const auto until = Clock::now() + std::chrono::seconds(5);;) {
    auto metrics = http.Get("/metrics");
    completed = metrics ? SumOfMetric(metrics->body, "sgalign_jobs_completed_total") : -1;
    if (completed >= static_cast<double>(accepted.size()) || Clock::now() > until) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  print_codes("  final states", final_states);
  fmt::print(
      "  not terminal {}; completions counted by the server {} (accepted {}); all done "
      "after {:.1f} s\n",
      unfinished, completed, accepted.size(),
      std::chrono::duration<double>(Clock::now() - start).count());

  // 3. Synchronous Align latency: idle, then while a mosaic runs.
  const auto sync_align = [&](std::vector<double>* ms, std::map<std::string, int>* codes) {
    v1::AlignJob align = align_request.spec().align();
    v1::AlignResult result;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    const auto t0 = Clock::now();
    const grpc::Status status = stub->Align(&context, align, &result);
    const double took = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    (*codes)[CodeName(static_cast<int>(status.error_code()))]++;
    if (status.ok()) ms->push_back(took);
  };
  std::vector<double> idle_ms, loaded_ms;
  std::map<std::string, int> idle_codes, loaded_codes;
  for (int i = 0; i < a.sync_calls && Clock::now() < deadline; ++i)
    sync_align(&idle_ms, &idle_codes);
  fmt::print("sync Align, idle server: {} calls, p50 {:.1f} ms, p99 {:.1f} ms\n", idle_ms.size(),
             Percentile(idle_ms, 0.5), Percentile(idle_ms, 0.99));
  print_codes("  answers", idle_codes);

  std::vector<v1::SceneInput> mosaic_scenes;
  for (int i = 0; i < a.mosaic_scenes; ++i) {
    SyntheticPairConfig c;
    c.seed = 100 + static_cast<std::uint64_t>(i);
    mosaic_scenes.push_back(
        client::SceneByRef(upload(MakeSyntheticPair(room_scene, room.width, c).source)));
  }
  v1::SubmitJobRequest mosaic_request;
  *mosaic_request.mutable_spec() = client::MosaicSpec(mosaic_scenes);
  v1::Job mosaic;
  {
    grpc::ClientContext context;
    const grpc::Status status = stub->SubmitJob(&context, mosaic_request, &mosaic);
    if (!status.ok()) {
      std::cerr << "service_load: mosaic submit: " << status.error_message() << "\n";
      return 1;
    }
  }
  const auto mosaic_running = [&] {
    grpc::ClientContext context;
    v1::GetJobRequest get;
    get.set_job_id(mosaic.job_id());
    v1::Job job;
    if (!stub->GetJob(&context, get, &job).ok()) return false;
    mosaic = job;
    return job.state() == v1::JOB_STATE_QUEUED || job.state() == v1::JOB_STATE_RUNNING;
  };
  int during = 0;
  while (during < a.sync_calls && mosaic_running() && Clock::now() < deadline) {
    sync_align(&loaded_ms, &loaded_codes);
    ++during;
  }
  fmt::print(
      "sync Align while a {}-scene mosaic runs: {} calls, {} answered OK: p50 {:.1f} ms, "
      "p99 {:.1f} ms (mosaic progress then {}/{})\n",
      a.mosaic_scenes, during, loaded_ms.size(), Percentile(loaded_ms, 0.5),
      Percentile(loaded_ms, 0.99), mosaic.progress().done(), mosaic.progress().total());
  print_codes("  answers", loaded_codes);
  while (mosaic_running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  fmt::print("mosaic: {} after {:.1f} s in all\n", v1::JobState_Name(mosaic.state()),
             std::chrono::duration<double>(Clock::now() - start).count());
  if (mosaic.state() == v1::JOB_STATE_QUEUED || mosaic.state() == v1::JOB_STATE_RUNNING) {
    grpc::ClientContext context;
    v1::CancelJobRequest cancel;
    cancel.set_job_id(mosaic.job_id());
    v1::Job cancelled;
    (void)stub->CancelJob(&context, cancel, &cancelled);
  }
  server.Shutdown();

  const bool pass = unexpected == 0 && distinct.size() == accepted.size() && unfinished == 0 &&
                    static_cast<std::size_t>(completed) == accepted.size();
  fmt::print("result: {}\n", pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

}  // namespace
}  // namespace sgalign::bench

int main(int argc, char** argv) {
  sgalign::bench::Args a;
  CLI::App app{"service_load: a loopback submit storm and sync-call latency under a mosaic"};
  app.add_option("--grpc", a.grpc, "concurrent gRPC submits")->check(CLI::Range(0, 5000));
  app.add_option("--rest", a.rest, "concurrent REST submits")->check(CLI::Range(0, 5000));
  app.add_option("--max-queue-depth", a.max_queue_depth, "the server's queue depth limit")
      ->check(CLI::PositiveNumber);
  app.add_option("--workers", a.workers, "in-process worker slots")->check(CLI::Range(1, 64));
  app.add_option("--mosaic-scenes", a.mosaic_scenes, "scenes of the mosaic")
      ->check(CLI::Range(2, 500));
  app.add_option("--sync-calls", a.sync_calls, "synchronous Align calls per phase")
      ->check(CLI::Range(1, 10000));
  app.add_option("--time-limit-s", a.time_limit_s, "bound on every wait")
      ->check(CLI::Range(10, 7200));
  app.add_option("--model", a.model, "safetensors weights, or random-init");
  CLI11_PARSE(app, argc, argv);
  try {
    return sgalign::bench::Run(a);
  } catch (const std::exception& e) {
    std::cerr << "service_load: " << e.what() << "\n";
    return 1;
  }
}
