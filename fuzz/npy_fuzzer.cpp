// data.npy from untrusted bytes, as LoadAnyInput reads one (sgalign/io/load_any.h): the .npy
// parser, the sub-scan dump reader, then the scene graph of the labelled cloud, validated.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz/fuzz_check.h"
#include "sgalign/core/validation.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/npy.h"

using sgalign::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto array = sgalign::ParseNpy(std::span<const std::uint8_t>(data, size));
  if (!array.ok()) return 0;
  Check(array->data.size() == array->num_items() * array->item_size,
        "the data of a parsed array matches its shape and item size");
  for (const sgalign::NpyField& f : array->fields) {
    Check(f.offset + f.size <= array->item_size, "every field lies inside the item");
  }
  auto cloud = sgalign::SubscanFromNpy(*array);
  if (!cloud.ok()) return 0;
  const std::size_t n = cloud->size();
  for (std::size_t labels :
       {cloud->object_id.size(), cloud->global_id.size(), cloud->nyu40.size(),
        cloud->eigen13.size(), cloud->rio27.size(), cloud->points.rgb.size()}) {
    Check(labels == 0 || labels == n, "a label column is empty or has one value per point");
  }
  const sgalign::SceneGraph graph = sgalign::SceneGraphFromLabelledCloud(*cloud, "data");
  (void)sgalign::ValidateSceneGraph(graph);
  return 0;
}
