// Scene graphs' content address and stored form. The conversion between the API message and
// the library type is proto/scene_graph_proto.h (SceneFromProto, SceneToProto), which the client
// shares.
//
// Scene ref: "sha256:" + hex SHA-256 of CanonicalSceneBytes() of the canonical form of a scene
// (objects sorted by id, relationships sorted by (subject, object, predicate); nothing else
// reordered). Two uploads of the same scene, in any object order, get the same ref; the store
// keeps the canonical form, so a ref always denotes exactly one scene.
//
// Pure functions; thread-safe.
#pragma once

#include <string>
#include <string_view>

#include "proto/scene_graph_proto.h"
#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::service {

// Sorts objects by id and relationships by (subject, object, predicate).
void Canonicalize(SceneGraph* scene);

// A versioned, platform-independent byte encoding of every field of the scene (floats by their
// IEEE-754 bits, little endian). Apply to a canonicalized scene.
std::string CanonicalSceneBytes(const SceneGraph& scene);

// "sha256:<64 lowercase hex>" of CanonicalSceneBytes(scene).
std::string SceneRefOf(const SceneGraph& scene);

// Hex SHA-256 of arbitrary bytes.
std::string Sha256Hex(std::string_view bytes);

// True for "sha256:" followed by 64 lowercase hex digits.
bool IsWellFormedSceneRef(std::string_view ref);

// Bytes kept in the SceneStore for a canonicalized scene, and back.
std::string EncodeStoredScene(const SceneGraph& scene);
StatusOr<SceneGraph> DecodeStoredScene(const std::string& bytes);

}  // namespace sgalign::service
