#include "sgalign/generator/catalogue.h"

#include <array>

namespace sgalign::generator {
namespace {

// RIO27 numbering used here: 1 wall, 2 floor, 3 cabinet, 4 bed, 5 chair, 6 sofa, 7 table,
// 8 door, 9 window, 10 counter, 11 shelf, 12 curtain, 13 pillow, 14 clothes, 15 ceiling,
// 16 fridge, 17 tv, 18 towel, 19 plant, 20 box, 21 nightstand, 22 toilet, 23 sink, 24 lamp,
// 25 bathtub, 26 object, 27 blanket. Eigen13: 1 bed, 2 books, 3 ceiling, 4 chair, 5 floor,
// 6 furniture, 7 objects, 8 picture, 9 sofa, 10 table, 11 tv, 12 wall, 13 window.
constexpr std::array<LabelInfo, kNumLabels> kLabels = {{
    {Label::kWall, "wall", 1, 1, 12, 1},
    {Label::kFloor, "floor", 2, 2, 5, 2},
    {Label::kCeiling, "ceiling", 3, 22, 3, 15},
    {Label::kDoor, "door", 4, 8, 12, 8},
    {Label::kWindow, "window", 5, 9, 13, 9},
    {Label::kChair, "chair", 6, 5, 4, 5},
    {Label::kArmchair, "armchair", 7, 5, 4, 5},
    {Label::kStool, "stool", 8, 39, 4, 5},
    {Label::kTable, "table", 9, 7, 10, 7},
    {Label::kDesk, "desk", 10, 14, 10, 7},
    {Label::kSofa, "sofa", 11, 6, 9, 6},
    {Label::kBed, "bed", 12, 4, 1, 4},
    {Label::kCabinet, "cabinet", 13, 3, 6, 3},
    {Label::kKitchenCabinet, "kitchen cabinet", 14, 3, 6, 3},
    {Label::kShelf, "shelf", 15, 15, 6, 11},
    {Label::kWardrobe, "wardrobe", 16, 39, 6, 3},
    {Label::kNightstand, "nightstand", 17, 32, 6, 21},
    {Label::kCounter, "counter", 18, 12, 6, 10},
    {Label::kTv, "tv", 19, 25, 11, 17},
    {Label::kMonitor, "monitor", 20, 40, 11, 26},
    {Label::kLamp, "lamp", 21, 35, 7, 24},
    {Label::kRadiator, "radiator", 22, 39, 6, 26},
    {Label::kRefrigerator, "refrigerator", 23, 24, 6, 16},
    {Label::kToilet, "toilet", 24, 33, 7, 22},
    {Label::kSink, "sink", 25, 34, 7, 23},
    {Label::kBathtub, "bathtub", 26, 36, 7, 25},
    {Label::kTowel, "towel", 27, 27, 7, 18},
    {Label::kMirror, "mirror", 28, 19, 7, 26},
    {Label::kPillow, "pillow", 29, 18, 7, 13},
    {Label::kCurtain, "curtain", 30, 16, 13, 12},
    {Label::kClothes, "clothes", 31, 21, 7, 14},
    {Label::kBlanket, "blanket", 32, 40, 7, 27},
    {Label::kRug, "rug", 33, 20, 5, 26},
    {Label::kBox, "box", 34, 29, 7, 20},
    {Label::kPlant, "plant", 35, 40, 7, 19},
    {Label::kTrashCan, "trash can", 36, 39, 7, 26},
    {Label::kBag, "bag", 37, 37, 7, 26},
    {Label::kBook, "book", 38, 23, 2, 26},
    {Label::kPicture, "picture", 39, 11, 8, 26},
    {Label::kBasket, "basket", 40, 40, 7, 26},
    {Label::kBottle, "bottle", 41, 40, 7, 26},
    {Label::kObject, "object", 42, 40, 7, 26},
}};

constexpr std::array<ColorWord, 14> kColors = {{
    {"white", {236, 234, 228}},
    {"black", {34, 33, 36}},
    {"grey", {128, 128, 130}},
    {"brown", {118, 80, 52}},
    {"beige", {212, 192, 158}},
    {"blue", {52, 82, 158}},
    {"red", {168, 42, 40}},
    {"green", {62, 128, 64}},
    {"yellow", {218, 196, 64}},
    {"orange", {216, 126, 44}},
    {"pink", {218, 150, 170}},
    {"purple", {118, 62, 138}},
    {"silver", {188, 190, 196}},
    {"dark", {70, 62, 58}},
}};

}  // namespace

const LabelInfo& Info(Label label) { return kLabels[static_cast<std::size_t>(label)]; }

std::span<const LabelInfo> AllLabels() { return kLabels; }

std::optional<Label> LabelFromName(std::string_view name) {
  for (const LabelInfo& info : kLabels) {
    if (info.name == name) return info.label;
  }
  return std::nullopt;
}

bool IsStructural(Label label) {
  return label == Label::kWall || label == Label::kFloor || label == Label::kCeiling;
}

std::span<const ColorWord> ColorWords() { return kColors; }

const ColorWord& ColorByName(std::string_view word) {
  for (const ColorWord& c : kColors) {
    if (c.word == word) return c;
  }
  return kColors[0];
}

float Luminance(const Rgb& rgb) {
  return (0.2126F * rgb[0] + 0.7152F * rgb[1] + 0.0722F * rgb[2]) / 255.0F;
}

std::span<const Label> SimilarLabels(Label label) {
  using L = Label;
  static const std::array<L, 3> kChairLike = {L::kArmchair, L::kStool, L::kSofa};
  static const std::array<L, 2> kArmchairLike = {L::kChair, L::kSofa};
  static const std::array<L, 2> kStoolLike = {L::kChair, L::kTable};
  static const std::array<L, 3> kTableLike = {L::kDesk, L::kCounter, L::kNightstand};
  static const std::array<L, 2> kDeskLike = {L::kTable, L::kCounter};
  static const std::array<L, 3> kSofaLike = {L::kArmchair, L::kBed, L::kChair};
  static const std::array<L, 2> kBedLike = {L::kSofa, L::kBlanket};
  static const std::array<L, 4> kCabinetLike = {L::kKitchenCabinet, L::kShelf, L::kNightstand,
                                                L::kBox};
  static const std::array<L, 3> kShelfLike = {L::kCabinet, L::kWardrobe, L::kBox};
  static const std::array<L, 2> kWardrobeLike = {L::kCabinet, L::kRefrigerator};
  static const std::array<L, 2> kCounterLike = {L::kTable, L::kKitchenCabinet};
  static const std::array<L, 3> kScreenLike = {L::kMonitor, L::kPicture, L::kMirror};
  static const std::array<L, 3> kMonitorLike = {L::kTv, L::kPicture, L::kBox};
  static const std::array<L, 2> kLampLike = {L::kPlant, L::kObject};
  static const std::array<L, 2> kRadiatorLike = {L::kCabinet, L::kObject};
  static const std::array<L, 2> kSoftLike = {L::kClothes, L::kTowel};
  static const std::array<L, 3> kClothesLike = {L::kTowel, L::kBag, L::kBlanket};
  static const std::array<L, 3> kTowelLike = {L::kClothes, L::kCurtain, L::kBlanket};
  static const std::array<L, 2> kPictureLike = {L::kMirror, L::kWindow};
  static const std::array<L, 3> kBoxLike = {L::kObject, L::kBasket, L::kCabinet};
  static const std::array<L, 2> kSmallLike = {L::kBox, L::kBottle};
  static const std::array<L, 2> kBinLike = {L::kBasket, L::kBox};
  static const std::array<L, 2> kWallLike = {L::kDoor, L::kCurtain};
  static const std::array<L, 1> kFloorLike = {L::kRug};
  static const std::array<L, 1> kCeilingLike = {L::kWall};
  static const std::array<L, 2> kDoorLike = {L::kWall, L::kWardrobe};
  static const std::array<L, 2> kWindowLike = {L::kPicture, L::kCurtain};
  static const std::array<L, 2> kCurtainLike = {L::kTowel, L::kWindow};
  static const std::array<L, 2> kBathLike = {L::kSink, L::kToilet};
  static const std::array<L, 2> kPlantLike = {L::kLamp, L::kObject};
  static const std::array<L, 2> kRugLike = {L::kFloor, L::kBlanket};
  switch (label) {
    case L::kChair: return kChairLike;
    case L::kArmchair: return kArmchairLike;
    case L::kStool: return kStoolLike;
    case L::kTable: return kTableLike;
    case L::kDesk: return kDeskLike;
    case L::kSofa: return kSofaLike;
    case L::kBed: return kBedLike;
    case L::kCabinet: case L::kKitchenCabinet: case L::kNightstand: return kCabinetLike;
    case L::kShelf: return kShelfLike;
    case L::kWardrobe: case L::kRefrigerator: return kWardrobeLike;
    case L::kCounter: return kCounterLike;
    case L::kTv: return kScreenLike;
    case L::kMonitor: return kMonitorLike;
    case L::kLamp: return kLampLike;
    case L::kRadiator: return kRadiatorLike;
    case L::kPillow: return kSoftLike;
    case L::kClothes: case L::kBag: return kClothesLike;
    case L::kTowel: case L::kBlanket: return kTowelLike;
    case L::kPicture: case L::kMirror: return kPictureLike;
    case L::kBox: case L::kBasket: return kBoxLike;
    case L::kObject: case L::kBottle: case L::kBook: return kSmallLike;
    case L::kTrashCan: return kBinLike;
    case L::kWall: return kWallLike;
    case L::kFloor: return kFloorLike;
    case L::kCeiling: return kCeilingLike;
    case L::kDoor: return kDoorLike;
    case L::kWindow: return kWindowLike;
    case L::kCurtain: return kCurtainLike;
    case L::kToilet: case L::kSink: case L::kBathtub: return kBathLike;
    case L::kPlant: return kPlantLike;
    case L::kRug: return kRugLike;
    case L::kCount: break;
  }
  return kSmallLike;
}

}  // namespace sgalign::generator
