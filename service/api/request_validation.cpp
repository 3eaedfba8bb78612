#include "service/api/request_validation.h"

#include <algorithm>
#include <cstring>

#include "service/api/scene_codec.h"

namespace sgalign::service {
namespace {

bool IsAttributeKind(const std::string& kind) {
  return std::any_of(kAttributeKinds.begin(), kAttributeKinds.end(),
                     [&kind](const char* k) { return kind == k; });
}

bool IsPrintableAscii(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x21 && c <= 0x7E; });
}

}  // namespace

StatusOr<SceneGraph> ValidatedScene(const v1::SceneGraph& proto, const RequestLimits& limits,
                                    const std::string& where) {
  // Cheap size checks first, before any allocation proportional to the input.
  if (static_cast<std::size_t>(proto.objects_size()) > limits.scene.max_objects) {
    return ResourceExhausted("{}: scene {}: {} objects exceed the limit of {}", where,
                             proto.scene_id(), proto.objects_size(), limits.scene.max_objects);
  }
  auto scene = SceneFromProto(proto);
  if (!scene.ok()) return scene.status().WithContext(where);
  Status valid = ValidateSceneGraph(*scene, limits.scene);
  if (!valid.ok()) return valid.WithContext(where);
  for (const SceneObject& o : scene->objects) {
    if (o.label.empty()) {
      return InvalidArgument("{}: scene {}: object {} has an empty label", where,
                             proto.scene_id(), o.id);
    }
    for (const auto& [kind, words] : o.attributes) {
      if (!IsAttributeKind(kind)) {
        return InvalidArgument(
            "{}: scene {}: object {}: unknown attribute kind '{}' (known: color, shape, "
            "material, texture, state, size, lexical, other)",
            where, proto.scene_id(), o.id, kind);
      }
    }
  }
  Canonicalize(&*scene);
  return scene;
}

Status CheckIdempotencyKey(const std::string& key, const RequestLimits& limits) {
  if (key.empty()) return Status::Ok();
  if (key.size() > limits.max_idempotency_key_length) {
    return InvalidArgument("idempotency_key of {} characters exceeds {}", key.size(),
                           limits.max_idempotency_key_length);
  }
  if (!IsPrintableAscii(key)) {
    return InvalidArgument("idempotency_key must be printable ASCII without spaces");
  }
  return Status::Ok();
}

Status CheckJobId(const std::string& job_id) {
  if (job_id.empty()) return InvalidArgument("job_id is empty");
  if (job_id.size() > 128 || !IsPrintableAscii(job_id)) {
    return InvalidArgument("job_id is malformed");
  }
  return Status::Ok();
}

}  // namespace sgalign::service
