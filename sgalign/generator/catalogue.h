// The generator's label catalogue: the 3RScan-like classes a room is made of, their class ids
// (3RScan global id, NYU40, Eigen13, RIO27), and the attribute vocabulary (3DSSG kinds: color,
// shape, material, texture, state, size, lexical, other) from which objects take their words.
//
// The shares of the labels in generated scans are calibrated to the real 3RScan shares of
// benchmark.md ("Real 3RScan/3DSSG statistics"); the global ids are this generator's own
// numbering (documented in docs/benchmark-data.md), not the real 3RScan ids.
//
// Thread-safety: immutable tables, safe from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "sgalign/core/scene_graph.h"

namespace sgalign::generator {

enum class Label : std::uint8_t {
  kWall, kFloor, kCeiling, kDoor, kWindow,
  kChair, kArmchair, kStool, kTable, kDesk, kSofa, kBed, kCabinet, kKitchenCabinet, kShelf,
  kWardrobe, kNightstand, kCounter, kTv, kMonitor, kLamp, kRadiator, kRefrigerator, kToilet,
  kSink, kBathtub, kTowel, kMirror, kPillow, kCurtain, kClothes, kBlanket, kRug, kBox, kPlant,
  kTrashCan, kBag, kBook, kPicture, kBasket, kBottle, kObject,
  kCount
};

inline constexpr int kNumLabels = static_cast<int>(Label::kCount);

struct LabelInfo {
  Label label;
  std::string_view name;   // the 3RScan label text
  std::int32_t global_id;  // this generator's class id (1-based)
  std::uint8_t nyu40;
  std::uint8_t eigen13;
  std::uint8_t rio27;
};

const LabelInfo& Info(Label label);
std::span<const LabelInfo> AllLabels();
std::optional<Label> LabelFromName(std::string_view name);

// Walls, floor and ceiling: always kept as nodes, never moved or removed in rescans.
bool IsStructural(Label label);

// A colour word of the 3DSSG vocabulary with the RGB its points are drawn around.
struct ColorWord {
  std::string_view word;
  Rgb rgb;
};
std::span<const ColorWord> ColorWords();
const ColorWord& ColorByName(std::string_view word);  // the first entry when unknown
// Relative luminance in [0, 1] (Rec. 709 weights), the quantity "brighter/darker than" compares.
float Luminance(const Rgb& rgb);

// Labels a scene-graph predictor confuses with this one (similar shape or function), used by the
// "predicted graph" set and by relabelling in rescans. Never empty.
std::span<const Label> SimilarLabels(Label label);

}  // namespace sgalign::generator
