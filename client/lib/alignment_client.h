// AlignmentClient: the C++ client of the sgalign service (sgalign.v1.SceneAlignment over gRPC).
// Start here to call the service from C++; the proto (proto/sgalign/v1/sgalign.proto) is the
// contract for other languages.
//
//   auto client = AlignmentClient::Connect({.server = "127.0.0.1:50051"});
//   auto src = (*client)->UploadScene(source_graph);          // content-addressed scene ref
//   v1::JobSpec spec = AlignSpec(SceneByRef(src->scene_ref()), SceneInline(reference_graph));
//   auto job = (*client)->Submit(spec);
//   auto done = (*client)->Follow(job->job_id(), [](const v1::Job& j) { /* progress */ });
//
// Every call returns the server's status as a sgalign::Status with the same code
// (INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED, UNAUTHENTICATED, DEADLINE_EXCEEDED,
// UNAVAILABLE when the server cannot be reached, ...). Each call has a deadline
// (ClientOptions::call_timeout unless the call takes its own).
//
// Thread-safety: a client may be used from many threads at once (gRPC channels and stubs are
// thread-safe).
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::client {

struct ClientOptions {
  std::string server = "127.0.0.1:50051";    // host:port of the gRPC front end
  std::string token;                         // bearer token; empty = none
  bool tls = false;                          // TLS with the system roots, or tls_ca_file
  std::string tls_ca_file;                   // PEM roots to trust (implies tls)
  std::chrono::milliseconds call_timeout{60'000};
  std::size_t max_message_bytes = 256U << 20;
};

struct SubmitOptions {
  std::string idempotency_key;
  std::optional<std::chrono::milliseconds> job_timeout;  // the job's own deadline
};

struct ListOptions {
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  v1::JobKind kind = v1::JOB_KIND_UNSPECIFIED;
  int page_size = 50;
  std::string page_token;
};

class AlignmentClient {
 public:
  virtual ~AlignmentClient() = default;

  // Creates the channel (connection happens lazily, on the first call). INVALID_ARGUMENT for
  // an unreadable CA file.
  static StatusOr<std::unique_ptr<AlignmentClient>> Connect(const ClientOptions& options);

  virtual StatusOr<v1::UploadSceneResponse> UploadScene(const SceneGraph& scene) = 0;
  virtual StatusOr<v1::GetSceneResponse> GetScene(const std::string& scene_ref,
                                                  bool include_scene) = 0;
  virtual StatusOr<v1::Job> Submit(const v1::JobSpec& spec, const SubmitOptions& options = {}) = 0;
  virtual StatusOr<v1::Job> GetJob(const std::string& job_id) = 0;
  virtual StatusOr<v1::Job> CancelJob(const std::string& job_id) = 0;
  virtual StatusOr<v1::ListJobsResponse> ListJobs(const ListOptions& options) = 0;
  // Blocks on the server until the job is terminal or `timeout` passes (then the job is returned
  // as it is).
  virtual StatusOr<v1::Job> WaitJob(const std::string& job_id,
                                    std::chrono::milliseconds timeout) = 0;
  // Follows StreamJobProgress: calls `on_update` for every snapshot and returns the terminal job.
  // DEADLINE_EXCEEDED if `timeout` passes first.
  virtual StatusOr<v1::Job> Follow(const std::string& job_id,
                                   const std::function<void(const v1::Job&)>& on_update,
                                   std::chrono::milliseconds timeout) = 0;

  // Synchronous calls (through the service's queue), with `timeout` as the call's deadline.
  virtual StatusOr<v1::AlignResult> Align(const v1::AlignJob& job,
                                          std::chrono::milliseconds timeout) = 0;
  virtual StatusOr<v1::OverlapResult> CheckOverlap(const v1::OverlapJob& job,
                                                   std::chrono::milliseconds timeout) = 0;
  virtual StatusOr<v1::RegistrationResult> Register(const v1::RegisterJob& job,
                                                    std::chrono::milliseconds timeout) = 0;
  virtual StatusOr<v1::ChangesResult> DetectChanges(const v1::ChangesJob& job,
                                                    std::chrono::milliseconds timeout) = 0;
  virtual StatusOr<v1::LocalizeResult> Localize(const v1::LocalizeJob& job,
                                                std::chrono::milliseconds timeout) = 0;
};

// Scene inputs and job specs.
v1::SceneInput SceneByRef(const std::string& scene_ref);
v1::SceneInput SceneInline(const SceneGraph& scene);
v1::JobSpec AlignSpec(v1::SceneInput source, v1::SceneInput reference,
                      const v1::AlignOptions& options = {});
v1::JobSpec OverlapSpec(v1::SceneInput source, v1::SceneInput reference,
                        const v1::AlignOptions& options = {});
v1::JobSpec RegisterSpec(v1::SceneInput source, v1::SceneInput reference,
                         const v1::RegisterOptions& options = {});
v1::JobSpec MosaicSpec(std::vector<v1::SceneInput> scenes, const v1::MosaicOptions& options = {});
// Localisation of a scan in a prior map: a scene (LocalizeInScene) or a mosaic job that succeeded.
v1::JobSpec LocalizeInScene(v1::SceneInput scan, v1::SceneInput map,
                            const v1::LocalizeOptions& options = {});
v1::JobSpec LocalizeInMosaic(v1::SceneInput scan, const std::string& mosaic_job_id,
                             const v1::LocalizeOptions& options = {});
// Change detection: the rescan (in its own frame) against the reference scan of the room.
v1::JobSpec ChangesSpec(v1::SceneInput reference, v1::SceneInput rescan,
                        const v1::ChangeDetectionOptions& options = {});

}  // namespace sgalign::client
