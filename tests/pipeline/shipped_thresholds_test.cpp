// The shipped thresholds are the ones `sgalign tune` chose on the validation split: the
// pipeline's defaults (AlignOptions, each model's similarity floor) equal the fixed points
// recorded in docs/tune/<model>.json. Changing a default without re-tuning fails here.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/model/sgaligner_model.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {
namespace {

nlohmann::json ReadTuned(const std::string& model) {
  const std::filesystem::path path =
      std::filesystem::path(SGALIGN_SOURCE_DIR) / "docs" / "tune" / (model + ".json");
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return in.good() ? nlohmann::json::parse(in) : nlohmann::json::object();
}

float Shipped(const std::string& name, std::string_view variant) {
  const AlignOptions o;
  if (name == "min_similarity") return DefaultMinSimilarity(variant);
  if (name == "consistency_threshold") return o.consistency_threshold;
  if (name == "consistency_size_factor") return o.consistency_size_factor;
  if (name == "consistency_bonus") return o.consistency_bonus;
  if (name == "verify_threshold") return o.verify_threshold;
  if (name == "verify_candidates") return static_cast<float>(o.verify_candidates);
  if (name == "min_coverage") return o.min_coverage;
  if (name == "overlap_threshold") return o.overlap_threshold;
  ADD_FAILURE() << "a tuned parameter this test does not know: " << name;
  return -1.F;
}

void ExpectShippedIsTheFixedPoint(const std::string& model, std::string_view variant,
                                  std::size_t parameters) {
  const nlohmann::json t = ReadTuned(model);
  ASSERT_TRUE(t.contains("chosen")) << model;
  EXPECT_EQ(t.value("split", ""), "val");
  EXPECT_EQ(t.value("start", ""), "prior");
  EXPECT_TRUE(t.value("converged", false)) << model;
  EXPECT_TRUE(t.value("reproduces_shipped", false)) << model;
  EXPECT_EQ(t["chosen"].size(), parameters) << model;
  for (const auto& [name, value] : t["chosen"].items()) {
    EXPECT_FLOAT_EQ(value.get<float>(), Shipped(name, variant)) << model << " " << name;
  }
}

TEST(ShippedThresholds, SharedOnesAndTheInvariantFloorAreTheTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-inv", model::kInvariantModelVariant, 8);
}

TEST(ShippedThresholds, ThePaperFaithfulFloorIsItsTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgaligner", "sgaligner", 1);
}

}  // namespace
}  // namespace sgalign
