#include "service/metrics/service_metrics.h"

#include <algorithm>
#include <atomic>
#include <mutex>

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>

namespace sgalign::service {
namespace {

using prometheus::Counter;
using prometheus::Family;
using prometheus::Gauge;
using prometheus::Histogram;

// Seconds: from 1 ms (a cached align) to 10 min (a large mosaic's combine).
Histogram::BucketBoundaries DurationBuckets() {
  return {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
          1,     2.5,    5,     10,   30,    60,   120, 300,  600};
}

}  // namespace

struct ServiceMetrics::Families {
  explicit Families(prometheus::Registry& r)
      : submitted(prometheus::BuildCounter()
                      .Name("sgalign_jobs_submitted_total")
                      .Help("Jobs accepted by the front end, by job kind")
                      .Register(r)),
        completed(prometheus::BuildCounter()
                      .Name("sgalign_jobs_completed_total")
                      .Help("Jobs that reached a terminal state, by kind and outcome")
                      .Register(r)),
        queue_wait(prometheus::BuildHistogram()
                       .Name("sgalign_job_queue_wait_seconds")
                       .Help("Time from enqueue until a worker took the task, by task kind")
                       .Register(r)),
        run_time(prometheus::BuildHistogram()
                     .Name("sgalign_job_run_seconds")
                     .Help("Worker run time of a task, by task kind")
                     .Register(r)),
        retried(prometheus::BuildCounter()
                    .Name("sgalign_tasks_retried_total")
                    .Help("Tasks handed back to the queue for a retry, by task kind")
                    .Register(r)),
        dead_lettered(prometheus::BuildCounter()
                          .Name("sgalign_tasks_dead_lettered_total")
                          .Help("Tasks moved to the dead-letter list, by task kind")
                          .Register(r)),
        in_flight(prometheus::BuildGauge()
                      .Name("sgalign_jobs_in_flight")
                      .Help("Tasks running on this process's workers")
                      .Register(r)
                      .Add({})),
        workers(prometheus::BuildGauge()
                    .Name("sgalign_workers")
                    .Help("Worker slots (tasks run in parallel) in this process")
                    .Register(r)
                    .Add({})),
        queue_depth(prometheus::BuildGauge()
                        .Name("sgalign_queue_depth")
                        .Help("Tasks in the queue, not yet acknowledged (ready, delayed, running)")
                        .Register(r)
                        .Add({})),
        queue_in_flight(prometheus::BuildGauge()
                            .Name("sgalign_queue_in_flight")
                            .Help("Tasks delivered to a worker and not yet acknowledged")
                            .Register(r)
                            .Add({})),
        dead_letters(prometheus::BuildGauge()
                         .Name("sgalign_queue_dead_letters")
                         .Help("Tasks in the dead-letter list")
                         .Register(r)
                         .Add({})),
        scene_count(prometheus::BuildGauge()
                        .Name("sgalign_scene_store_scenes")
                        .Help("Scenes held by the scene store")
                        .Register(r)
                        .Add({})),
        scene_bytes(prometheus::BuildGauge()
                        .Name("sgalign_scene_store_bytes")
                        .Help("Bytes held by the scene store")
                        .Register(r)
                        .Add({})),
        requests(prometheus::BuildCounter()
                     .Name("sgalign_requests_total")
                     .Help("gRPC and REST requests, by RPC and gRPC status code")
                     .Register(r)),
        request_time(prometheus::BuildHistogram()
                         .Name("sgalign_request_duration_seconds")
                         .Help("Request handling time, by RPC")
                         .Register(r)),
        embedding_hits(prometheus::BuildCounter()
                           .Name("sgalign_embedding_cache_hits_total")
                           .Help("Scenes whose model inputs the pipeline found in its cache")
                           .Register(r)
                           .Add({})),
        embedding_misses(prometheus::BuildCounter()
                             .Name("sgalign_embedding_cache_misses_total")
                             .Help("Scenes the pipeline had to pre-process")
                             .Register(r)
                             .Add({})),
        embedding_entries(prometheus::BuildGauge()
                              .Name("sgalign_embedding_cache_entries")
                              .Help("Scenes held by the pipeline's feature cache")
                              .Register(r)
                              .Add({})),
        scene_hits(prometheus::BuildCounter()
                       .Name("sgalign_scene_cache_hits_total")
                       .Help("Scene lookups by a worker answered from its decoded-scene cache")
                       .Register(r)
                       .Add({})),
        scene_misses(prometheus::BuildCounter()
                         .Name("sgalign_scene_cache_misses_total")
                         .Help("Scene lookups by a worker that loaded and decoded the scene")
                         .Register(r)
                         .Add({})),
        uploads(prometheus::BuildCounter()
                    .Name("sgalign_scenes_uploaded_total")
                    .Help("Scenes received (uploaded or inline), by whether they were new")
                    .Register(r)),
        registrations(prometheus::BuildCounter()
                          .Name("sgalign_registrations_total")
                          .Help("Registrations run by workers (register jobs and mosaic pairs), "
                                "by the estimate the transform came from and the outcome")
                          .Register(r)),
        mosaic_pairs(
            prometheus::BuildCounter()
                .Name("sgalign_mosaic_pairs_total")
                .Help("Pairs of global mosaics by stage: screened, candidate (registered), "
                      "kept and rejected by the pose graph, failed registrations")
                .Register(r)),
        changes_objects(prometheus::BuildCounter()
                            .Name("sgalign_changes_objects_total")
                            .Help("Objects classified by changes jobs, by class: unchanged, "
                                  "moved, removed, added, relabelled")
                            .Register(r)),
        localizations(prometheus::BuildCounter()
                          .Name("sgalign_localizations_total")
                          .Help("Localize jobs finished by workers, by outcome: registered (the "
                                "registration's pose), map_refined (the pose refined on the "
                                "whole map), not_localized; and by map: scene, mosaic")
                          .Register(r)) {}

  Family<Counter>& submitted;
  Family<Counter>& completed;
  Family<Histogram>& queue_wait;
  Family<Histogram>& run_time;
  Family<Counter>& retried;
  Family<Counter>& dead_lettered;
  Gauge& in_flight;
  Gauge& workers;
  Gauge& queue_depth;
  Gauge& queue_in_flight;
  Gauge& dead_letters;
  Gauge& scene_count;
  Gauge& scene_bytes;
  Family<Counter>& requests;
  Family<Histogram>& request_time;
  Counter& embedding_hits;
  Counter& embedding_misses;
  Gauge& embedding_entries;
  Counter& scene_hits;
  Counter& scene_misses;
  Family<Counter>& uploads;
  Family<Counter>& registrations;
  Family<Counter>& mosaic_pairs;
  Family<Counter>& changes_objects;
  Family<Counter>& localizations;

  std::mutex sample_mu;
  JobQueue* queue = nullptr;      // guarded by sample_mu
  SceneStore* scenes = nullptr;   // guarded by sample_mu
  std::uint64_t last_hits = 0;    // guarded by sample_mu
  std::uint64_t last_misses = 0;  // guarded by sample_mu
};

ServiceMetrics::ServiceMetrics(prometheus::Registry& registry)
    : f_(std::make_unique<Families>(registry)) {}

ServiceMetrics::~ServiceMetrics() = default;

void ServiceMetrics::JobSubmitted(std::string_view kind) {
  f_->submitted.Add({{"kind", std::string(kind)}}).Increment();
}

void ServiceMetrics::JobCompleted(std::string_view kind, std::string_view outcome) {
  f_->completed.Add({{"kind", std::string(kind)}, {"outcome", std::string(outcome)}}).Increment();
}

void ServiceMetrics::TaskStarted(std::string_view task_kind, double queue_wait_seconds) {
  f_->queue_wait.Add({{"kind", std::string(task_kind)}}, DurationBuckets())
      .Observe(queue_wait_seconds);
  f_->in_flight.Increment();
}

void ServiceMetrics::TaskFinished(std::string_view task_kind, double run_seconds) {
  f_->run_time.Add({{"kind", std::string(task_kind)}}, DurationBuckets()).Observe(run_seconds);
  f_->in_flight.Decrement();
}

void ServiceMetrics::TaskRetried(std::string_view task_kind) {
  f_->retried.Add({{"kind", std::string(task_kind)}}).Increment();
}

void ServiceMetrics::TaskDeadLettered(std::string_view task_kind) {
  f_->dead_lettered.Add({{"kind", std::string(task_kind)}}).Increment();
}

void ServiceMetrics::AddWorkers(int delta) { f_->workers.Increment(delta); }

void ServiceMetrics::Request(std::string_view rpc, std::string_view code, double seconds) {
  f_->requests.Add({{"rpc", std::string(rpc)}, {"code", std::string(code)}}).Increment();
  f_->request_time.Add({{"rpc", std::string(rpc)}}, DurationBuckets()).Observe(seconds);
}

void ServiceMetrics::SceneCache(bool hit) {
  if (hit) {
    f_->scene_hits.Increment();
  } else {
    f_->scene_misses.Increment();
  }
}

void ServiceMetrics::SampleEmbeddingCache(std::uint64_t hits, std::uint64_t misses,
                                          std::size_t entries) {
  std::lock_guard lock(f_->sample_mu);
  if (hits > f_->last_hits) f_->embedding_hits.Increment(static_cast<double>(hits - f_->last_hits));
  if (misses > f_->last_misses) {
    f_->embedding_misses.Increment(static_cast<double>(misses - f_->last_misses));
  }
  f_->last_hits = std::max(f_->last_hits, hits);
  f_->last_misses = std::max(f_->last_misses, misses);
  f_->embedding_entries.Set(static_cast<double>(entries));
}

void ServiceMetrics::SceneUploaded(bool created) {
  f_->uploads.Add({{"created", created ? "true" : "false"}}).Increment();
}

void ServiceMetrics::Registration(std::string_view seed, bool success) {
  f_->registrations.Add({{"seed", std::string(seed)}, {"outcome", success ? "success" : "failed"}})
      .Increment();
}

void ServiceMetrics::MosaicPairs(std::string_view stage, std::int64_t count) {
  f_->mosaic_pairs.Add({{"stage", std::string(stage)}}).Increment(static_cast<double>(count));
}

void ServiceMetrics::ChangesObjects(std::string_view change_class, std::int64_t count) {
  f_->changes_objects.Add({{"class", std::string(change_class)}})
      .Increment(static_cast<double>(count));
}

void ServiceMetrics::SetBackendSources(JobQueue* queue, SceneStore* scenes) {
  std::lock_guard lock(f_->sample_mu);
  f_->queue = queue;
  f_->scenes = scenes;
}

void ServiceMetrics::SampleBackend() {
  std::lock_guard lock(f_->sample_mu);
  if (f_->queue != nullptr) {
    auto stats = f_->queue->Stats();
    if (stats.ok()) {
      f_->queue_depth.Set(static_cast<double>(stats->depth()));
      f_->queue_in_flight.Set(static_cast<double>(stats->in_flight));
      f_->dead_letters.Set(static_cast<double>(stats->dead_lettered));
    }
  }
  if (f_->scenes != nullptr) {
    auto stats = f_->scenes->Stats();
    if (stats.ok()) {
      f_->scene_count.Set(static_cast<double>(stats->scenes));
      f_->scene_bytes.Set(static_cast<double>(stats->bytes));
    }
  }
}

void ServiceMetrics::Localization(std::string_view outcome, std::string_view map) {
  f_->localizations.Add({{"outcome", std::string(outcome)}, {"map", std::string(map)}}).Increment();
}

}  // namespace sgalign::service
