// Scene graphs between the API message (sgalign.v1.SceneGraph) and the library type
// (sgalign::SceneGraph). Beside the generated code rather than in the service because both ends
// of the API convert: the service (service/api) and its client (client/), which must not
// depend on the service's internals.
//
// Pure functions; thread-safe.
#pragma once

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign {

// Structural checks of the message (packed arrays of the right length, attribute kinds unique);
// INVALID_ARGUMENT naming the object. Does not run ValidateSceneGraph.
StatusOr<SceneGraph> SceneFromProto(const v1::SceneGraph& proto);
void SceneToProto(const SceneGraph& scene, v1::SceneGraph* proto);

}  // namespace sgalign
