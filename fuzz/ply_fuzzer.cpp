// PLY from untrusted bytes (ascii, binary little and big endian; any elements, list properties),
// as LoadAnyInput reads one (sgalign/io/load_any.h): the vertex reader, then, for a labelled PLY,
// the scene graph of its labelled cloud, validated.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "sgalign/core/validation.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/ply.h"

using sgalign::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto cloud = sgalign::ParsePlyVertices(bytes);
  if (!cloud.ok()) return 0;
  const std::size_t n = cloud->size();
  for (std::size_t labels :
       {cloud->object_id.size(), cloud->global_id.size(), cloud->nyu40.size(),
        cloud->eigen13.size(), cloud->rio27.size(), cloud->points.rgb.size()}) {
    Check(labels == 0 || labels == n, "a label column is empty or has one value per point");
  }
  if (cloud->object_id.empty()) return 0;  // a plain cloud
  const sgalign::SceneGraph graph = sgalign::SceneGraphFromLabelledCloud(*cloud, "labels");
  (void)sgalign::ValidateSceneGraph(graph);
  return 0;
}
