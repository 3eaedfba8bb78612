// networkx node-link JSON (sgalign/io/node_link.h) from untrusted text: the reader with its
// validation; and every graph it accepts, written back by the writer, must read back to the same
// scene (ids, labels, attributes, class ids, centroids, boxes, relationships).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "sgalign/io/node_link.h"

namespace {

using sgalign::SceneGraph;
using sgalign::SceneObject;

bool SameObject(const SceneObject& a, const SceneObject& b) {
  const bool same_box =
      a.box.has_value() == b.box.has_value() &&
      (!a.box || (a.box->centre == b.box->centre && a.box->size == b.box->size &&
                  a.box->rotation == b.box->rotation));
  return a.id == b.id && a.label == b.label && a.attributes == b.attributes &&
         a.global_id == b.global_id && a.nyu40 == b.nyu40 && a.eigen13 == b.eigen13 &&
         a.rio27 == b.rio27 && a.centroid == b.centroid && same_box && a.points.empty() &&
         b.points.empty();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto read = sgalign::ParseNodeLinkJson(text, "fuzz");
  if (!read.ok()) return 0;
  const SceneGraph& scene = read->scene;
  const std::string written = sgalign::SceneGraphToNodeLinkJson(scene);
  auto again = sgalign::ParseNodeLinkJson(written, "fuzz");
  sgalign::fuzz::Check(again.ok(), "the writer's output of an accepted graph is read back");
  const SceneGraph& back = again->scene;
  sgalign::fuzz::Check(back.scene_id == scene.scene_id, "the scene id reads back");
  sgalign::fuzz::Check(back.objects.size() == scene.objects.size(), "every object reads back");
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    sgalign::fuzz::Check(SameObject(scene.objects[k], back.objects[k]),
                         "every object reads back equal to what was written");
  }
  sgalign::fuzz::Check(back.relationships == scene.relationships,
                       "the relationships read back as written");
  return 0;
}
