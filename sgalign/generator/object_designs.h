// Object designs: one parametric, multi-part shape per 3RScan-like category (a chair is a seat,
// a back and legs; a table a top and legs; a shelf side panels and boards ...), with random
// sizes in realistic ranges, a colour, a material, and the attribute words an annotator would
// give it (3DSSG kinds). A design is shared by every identical copy of an object in a room
// (four equal chairs around a table share one design): same shape parameters, same colour,
// same words. That is the hard case the benchmark must contain.
//
// Frame of a design: x to the right, y to the front, z up; the footprint is centred on the
// origin and the base is at z = 0. Wall-mounted designs have their back at y = bounds.min().y().
//
// Thread-safety: designs are immutable values once built; builders are pure given the Rng.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/generator/random.h"
#include "sgalign/generator/shapes.h"

namespace sgalign::generator {

enum class RoomType : std::uint8_t {
  kBedroom, kLivingRoom, kKitchen, kOffice, kBathroom, kCorridor, kCount
};
std::string_view RoomTypeName(RoomType type);

// A horizontal rectangle on top of a design where smaller objects can rest (a table top, a
// shelf board, a mattress), in the design frame.
struct SupportSurface {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();
  Eigen::Vector2f half = Eigen::Vector2f::Zero();
  float height = 0.0F;
  float clearance = 2.0F;  // free height above the surface (shelf boards: up to the next board)
  bool soft = false;       // bed, sofa: things lie on it
};

// What the object truly is (drives relationships and the attribute words).
struct DesignTruth {
  std::string color;     // primary colour word (catalogue ColorWords())
  std::string color2;    // optional second colour word
  std::string shape;     // shape word ("rectangular", "round", "flat", ...)
  std::string material;
  std::string texture;
  std::string state;
  std::string lexical;   // sub-type word ("office", "dining", "coffee", ...)
};

struct ObjectDesign {
  Label label = Label::kObject;
  std::vector<Primitive> parts;
  Eigen::AlignedBox3f bounds;  // of the parts, design frame
  std::vector<SupportSurface> surfaces;
  DesignTruth truth;
  AttributeMap attributes;     // the annotated words (a subset of the truth, 3DSSG kinds)
  bool movable = true;         // rescans may move it
  bool small = false;          // rests on furniture rather than the floor

  float Volume() const;
  Eigen::Vector3f Size() const { return bounds.sizes(); }
};

using DesignPtr = std::shared_ptr<const ObjectDesign>;

// Optional constraints a layout passes to a builder.
struct DesignRequest {
  Label label = Label::kObject;
  RoomType room = RoomType::kLivingRoom;
  float max_width = 10.0F;    // along x
  float max_depth = 10.0F;    // along y
  float max_height = 3.0F;
  float room_height = 2.6F;
  int variant = -1;           // builder-specific sub-type, -1 = random
};

// Variant of Label::kObject for plain clutter: one grey, white or beige box-like block with no
// distinctive part (harder benchmarks).
inline constexpr int kPlainClutterVariant = 7;

// Builds a design for any non-structural label. Never fails; sizes are clamped to the request.
ObjectDesign BuildDesign(const DesignRequest& request, Rng& rng);

// Structural designs: a wall segment (inner face at y = 0, facing +y), the floor and the
// ceiling of a width x depth room (ceiling's design frame has the ceiling plane at z = 0,
// facing down), a door or window set in a wall (wall plane at y = 0).
ObjectDesign BuildWall(float length, float height, const std::string& color, Rng& rng);
ObjectDesign BuildFloor(float width, float depth, Rng& rng);
ObjectDesign BuildCeiling(float width, float depth, Rng& rng);
ObjectDesign BuildDoor(float wall_space, Rng& rng);
ObjectDesign BuildWindow(float wall_space, float room_height, Rng& rng);

// Picks the annotated attribute words of a design from its truth (2.3-3.0 words per object on
// average, kinds in the 3DSSG order of frequency: lexical, color, texture, shape, material,
// state, size, other). `size_word` is "big"/"small"/"tall"/"low" or empty.
AttributeMap AnnotateAttributes(const DesignTruth& truth, const std::string& size_word,
                                Rng& rng);

}  // namespace sgalign::generator
