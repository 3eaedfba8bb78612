#include "sgalign/io/class_names.h"

#include <array>

namespace sgalign {
namespace {

constexpr std::array<std::string_view, 40> kNyu40 = {
    "wall",       "floor",          "cabinet",        "bed",
    "chair",      "sofa",           "table",          "door",
    "window",     "bookshelf",      "picture",        "counter",
    "blinds",     "desk",           "shelves",        "curtain",
    "dresser",    "pillow",         "mirror",         "floor mat",
    "clothes",    "ceiling",        "books",          "refridgerator",
    "television", "paper",          "towel",          "shower curtain",
    "box",        "whiteboard",     "person",         "night stand",
    "toilet",     "sink",           "lamp",           "bathtub",
    "bag",        "otherstructure", "otherfurniture", "otherprop",
};

constexpr std::array<std::string_view, 13> kEigen13 = {
    "bed",     "books", "ceiling", "chair", "floor", "furniture", "objects",
    "picture", "sofa",  "table",   "tv",    "wall",  "window",
};

constexpr std::array<std::string_view, 27> kRio27 = {
    "wall",    "floor",  "cabinet", "bed",     "chair",   "sofa",    "table",
    "door",    "window", "counter", "shelf",   "curtain", "pillow",  "clothes",
    "ceiling", "fridge", "tv",      "towel",   "plant",   "box",     "nightstand",
    "toilet",  "sink",   "lamp",    "bathtub", "object",  "blanket",
};

std::optional<std::string_view> Lookup(std::span<const std::string_view> names, std::int32_t id) {
  if (id < 1 || static_cast<std::size_t>(id) > names.size()) return std::nullopt;
  return names[static_cast<std::size_t>(id) - 1];
}

}  // namespace

std::span<const std::string_view> Nyu40ClassNames() { return kNyu40; }
std::span<const std::string_view> Eigen13ClassNames() { return kEigen13; }
std::span<const std::string_view> Rio27ClassNames() { return kRio27; }

std::optional<std::string_view> Nyu40ClassName(std::int32_t id) { return Lookup(kNyu40, id); }
std::optional<std::string_view> Eigen13ClassName(std::int32_t id) { return Lookup(kEigen13, id); }
std::optional<std::string_view> Rio27ClassName(std::int32_t id) { return Lookup(kRio27, id); }

std::string ObjectLabelFromClassIds(const ClassIds& ids) {
  for (const std::optional<std::string_view> name :
       {Nyu40ClassName(ids.nyu40), Rio27ClassName(ids.rio27), Eigen13ClassName(ids.eigen13)}) {
    if (name) return std::string(*name);
  }
  return ids.has_global_id ? "object-" + std::to_string(ids.global_id) : std::string("object");
}

}  // namespace sgalign
