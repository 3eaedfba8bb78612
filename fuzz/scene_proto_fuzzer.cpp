// sgalign.v1.SceneGraph bytes from an untrusted client, through what UploadScene and every job
// with an inline scene run (service/api/request_validation.h, scene_codec.h): the protobuf
// parser, ValidatedScene with the service's default limits, the scene ref; and the stored form
// of an accepted scene must decode to the same canonical scene (what a worker reads back).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_check.h"
#include "service/api/request_validation.h"
#include "service/api/scene_codec.h"

using sgalign::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sgalign::v1::SceneGraph proto;
  if (!proto.ParseFromArray(data, static_cast<int>(size))) return 0;
  static const sgalign::service::RequestLimits limits;
  auto scene = sgalign::service::ValidatedScene(proto, limits, "scene");
  if (!scene.ok()) return 0;
  const std::string ref = sgalign::service::SceneRefOf(*scene);
  Check(sgalign::service::IsWellFormedSceneRef(ref), "a scene's ref is well formed");
  auto stored = sgalign::service::DecodeStoredScene(sgalign::service::EncodeStoredScene(*scene));
  Check(stored.ok(), "the stored form of an accepted scene decodes");
  Check(sgalign::service::CanonicalSceneBytes(*stored) ==
            sgalign::service::CanonicalSceneBytes(*scene),
        "the stored form decodes to the same scene");
  Check(sgalign::service::SceneRefOf(*stored) == ref, "the decoded scene has the same ref");
  return 0;
}
