// A SubmitJobRequest as POST /v1/jobs receives it: untrusted JSON read with the REST gateway's
// own body parser (ParseRequestJson: proto JSON mapping, unknown fields refused), then
// AlignmentApi::SubmitJob, which validates every part before it stores anything: idempotency
// key, timeout, job kind, each inline scene (ValidatedScene) or scene ref, and the options
// (AlignOptionsFromProto, RegisterOptionsFromProto, MosaicOptionsFromProto).
//
// The API runs over a fresh embedded backend; after an input that stored something (an
// accepted job, its scenes) the backend is made again, so that every input meets the same
// state and a crash reproduces from its input alone.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "service/api/alignment_api.h"
#include "service/rest/rest_gateway.h"

namespace {

using namespace sgalign::service;

struct Api {
  Api() : backend(NewEmbeddedBackend()), api(backend, nullptr, ApiOptions{}) {}

  // True when nothing is stored: no job record, no scene.
  bool Empty() {
    auto jobs = backend.jobs->Count();
    auto scenes = backend.scenes->Stats();
    return jobs.ok() && *jobs == 0 && scenes.ok() && scenes->scenes == 0;
  }

  ServiceBackend backend;
  AlignmentApi api;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static std::unique_ptr<Api> state;
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  sgalign::v1::SubmitJobRequest request;
  if (!ParseRequestJson(body, &request).ok()) return 0;
  if (!state) state = std::make_unique<Api>();
  auto job = state->api.SubmitJob("default", request);
  if (!job.ok()) {
    // alignment_api.h: a request is validated completely before anything is stored.
    sgalign::fuzz::Check(state->Empty(), "a refused job request stores nothing");
    return 0;
  }
  sgalign::fuzz::Check(!job->job_id().empty() && job->state() == sgalign::v1::JOB_STATE_QUEUED,
                       "an accepted job has an id and is queued");
  state.reset();
  return 0;
}
