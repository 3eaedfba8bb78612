// Limits on requests and the checks every request passes before the service stores or enqueues
// anything. A failed check is INVALID_ARGUMENT (malformed) or RESOURCE_EXHAUSTED (over a limit)
// with a message that names the field, scene, object or relationship at fault.
//
// Pure functions; thread-safe.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::service {

struct RequestLimits {
  std::size_t max_message_bytes = 256U << 20;     // one gRPC message / REST body
  ValidationLimits scene;                          // per scene (sgalign/core/validation.h)
  int max_mosaic_scenes = 500;                     // batch size of a mosaic job
  std::size_t max_request_points = 100'000'000;    // all inline scenes of one request
  std::size_t max_idempotency_key_length = 128;
  std::chrono::seconds max_job_timeout{24 * 3600};
  std::chrono::seconds max_wait{600};              // WaitJob timeout cap
  std::chrono::seconds default_wait{30};
  std::chrono::seconds default_sync_timeout{120};  // synchronous calls without a deadline
};

// Converts and validates one scene from a request: structure (SceneFromProto),
// ValidateSceneGraph, non-empty labels and known attribute kinds. The result is canonicalized
// (scene_codec.h). `where` prefixes the message, e.g. "spec.mosaic.scenes[3]".
StatusOr<SceneGraph> ValidatedScene(const v1::SceneGraph& proto, const RequestLimits& limits,
                                    const std::string& where);

// Printable ASCII, 1..max length (an empty key means "none" and is not checked).
Status CheckIdempotencyKey(const std::string& key, const RequestLimits& limits);

// Job ids are what JobStore::Create made: printable, short. NOT_FOUND-worthy ids still pass.
Status CheckJobId(const std::string& job_id);

}  // namespace sgalign::service
