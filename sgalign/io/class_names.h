// The names of 3RScan's per-point class ids, and the label a loader gives an object that comes
// without objects.json (a labelled PLY or a data.npy read on its own).
//
// The three lists are the fixed public ones 3RScan's files number against (index = id, 1-based;
// 0 is "unlabelled" in every list):
//   NYU40   (1..40) the NYU Depth v2 40-class set (Gupta et al., CVPR 2013): wall ... otherprop
//   Eigen13 (1..13) the 13-class set of Eigen & Fergus (ICCV 2015): bed ... window
//   RIO27   (1..27) 3RScan's own 27-class set: wall ... blanket
// The names are spelled exactly as in those lists (NYU40's "refridgerator" included), so that
// labels compare equal to the ones other tools print. docs/file-formats.md lists them in full.
//
// Plain functions over constant tables; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace sgalign {

// The lists, without the unlabelled entry: element i is the name of id i + 1.
std::span<const std::string_view> Nyu40ClassNames();    // 40 names
std::span<const std::string_view> Eigen13ClassNames();  // 13 names
std::span<const std::string_view> Rio27ClassNames();    // 27 names

// The name of a class id; nullopt for 0 (unlabelled) and for ids beyond the list.
std::optional<std::string_view> Nyu40ClassName(std::int32_t id);
std::optional<std::string_view> Eigen13ClassName(std::int32_t id);
std::optional<std::string_view> Rio27ClassName(std::int32_t id);

// The class ids a 3RScan point (or object) carries; 0 = unknown.
struct ClassIds {
  std::int32_t global_id = 0;
  std::int32_t nyu40 = 0;
  std::int32_t eigen13 = 0;
  std::int32_t rio27 = 0;
  bool has_global_id = false;  // the source has a globalId column at all
};

// The label of an object known only by its class ids: the NYU40 name (the finest of the three
// lists) when nyu40 is within 1..40, else the RIO27 name (1..27), else the Eigen13 name (1..13),
// else "object-<global_id>" when the source has global ids, else "object".
std::string ObjectLabelFromClassIds(const ClassIds& ids);

}  // namespace sgalign
