// The shipped thresholds are the ones `sgalign tune` chose on the validation split: the
// pipeline's defaults (AlignOptions, each model's similarity floor) equal the fixed points
// recorded in docs/tune/<model>.json. Changing a default without re-tuning fails here.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/geometry/pose_graph.h"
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
  const PoseSearchConfig ps;
  if (name == "hypotheses") return static_cast<float>(ps.hypotheses);
  // No longer settings, fixed at what the tuning chose: the alternation's cap (kMaxRounds,
  // pose_search.cpp) and the frame-aware model's similarities alone (alignment_pipeline.cpp).
  if (name == "rounds") return 5.F;
  if (name == "frame_weight") return 1.F;
  if (name == "coarse_distance") return ps.coarse_distance;
  if (name == "fine_distance") return ps.fine_distance;
  if (name == "points_per_object") return static_cast<float>(ps.points_per_object);
  if (name == "max_tilt") return ps.max_tilt;
  if (name == "yaw_steps") return static_cast<float>(ps.yaw_steps);
  if (name == "screening_stride") return static_cast<float>(ps.screening_stride);
  const RegisterOptions r;
  if (name == "min_fitness") return r.min_fitness;
  if (name == "inlier_threshold") return r.inlier_threshold;
  if (name == "min_consistent") return static_cast<float>(o.min_consistent);
  if (name == "top_k") return static_cast<float>(o.top_k);
  if (name == "fit_coarse_distance") return r.fit_icp.distances.front();
  if (name == "fit_fine_distance") return r.fit_icp.distances.back();
  if (name == "fit_iterations") return static_cast<float>(r.fit_icp.iterations);
  if (name == "fit_max_tilt") return r.fit_icp.max_tilt;
  if (name == "fit_source_samples") return static_cast<float>(r.fit_source_samples);
  if (name == "fit_reference_samples") return static_cast<float>(r.fit_reference_samples);
  ADD_FAILURE() << "a tuned parameter this test does not know: " << name;
  return -1.F;
}

// `recorded_before_shipping`: the record was made before the defaults were set to its result
// (its reproduces_shipped says false); the defaults must still be its chosen values. `start`:
// where the tuning started (prior: the values before any tuning; shipped: a check that the
// defaults are a fixed point).
void ExpectShippedIsTheFixedPoint(const std::string& model, std::string_view variant,
                                  std::size_t parameters, bool recorded_before_shipping = false,
                                  const std::string& start = "prior") {
  const nlohmann::json t = ReadTuned(model);
  ASSERT_TRUE(t.contains("chosen")) << model;
  EXPECT_EQ(t.value("split", ""), "val");
  EXPECT_EQ(t.value("start", ""), start);
  EXPECT_TRUE(t.value("converged", false)) << model;
  if (!recorded_before_shipping) {
    EXPECT_TRUE(t.value("reproduces_shipped", false)) << model;
  }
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

TEST(ShippedThresholds, TheGraphOnlyFloorIsItsTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-graph", model::kGraphModelVariant, 1);
}

// The pose search's settings as they were (seven; two of them are constants now): the fixed point
// of `sgalign tune --parameters hypotheses,...` from the values it was written with
// (docs/tune/sgalign-inv-pose-search.md; 46 minutes on 2 cores, so recorded once, before
// points_per_object was set to its result, 64).
TEST(ShippedThresholds, ThePoseSearchSettingsAreTheirTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-inv-pose-search", model::kInvariantModelVariant, 7,
                               /*recorded_before_shipping=*/true);
}

// The five of those that are still settings, checked from the shipped values after
// points_per_object was set to its result: `sgalign tune --parameters hypotheses,coarse_distance,
// fine_distance,points_per_object,max_tilt --start shipped` (docs/tune/sgalign-inv-pose-search-
// check.md; one pass, 4 minutes on 2 cores).
TEST(ShippedThresholds, ThePoseSearchSettingsAreAFixedPointFromTheShippedValues) {
  ExpectShippedIsTheFixedPoint("sgalign-inv-pose-search-check", model::kInvariantModelVariant, 5,
                               /*recorded_before_shipping=*/false, "shipped");
}

// The yaw grid of the starts and the screening's stride: the fixed point of `sgalign tune
// --parameters yaw_steps,screening_stride --start shipped` (docs/tune/sgalign-inv-pose-search-
// starts.md; one pass, 5 minutes on 2 cores).
TEST(ShippedThresholds, TheYawGridAndTheScreeningStrideAreTheirTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-inv-pose-search-starts", model::kInvariantModelVariant, 2,
                               /*recorded_before_shipping=*/false, "shipped");
}

// The registration's acceptance (min_fitness, the inlier distance of its fitness), the
// verification's fewest consistent objects and the candidates of the fit on descriptors: the
// fixed point of `sgalign tune --parameters min_fitness,inlier_threshold,min_consistent,top_k`
// (docs/tune/sgalign-inv-registration.md), judged by the F1 of Register's fits.
TEST(ShippedThresholds, TheRegistrationSettingsAreTheirTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-inv-registration", model::kInvariantModelVariant, 4);
}

// All ten of the registration's settings, the final fit's six with them: `sgalign tune
// --parameters min_fitness,...,fit_reference_samples --start shipped` from the values shipped
// before (last ICP distance 0.04 m, 10 steps), three passes to a fixed point, the third run at
// the values shipped since (0.03 m, 20 steps); the fit's six judged by the soft F1 of the same
// fits (docs/tune/sgalign-inv-pose-fit.md).
TEST(ShippedThresholds, TheRegistrationAndFinalFitSettingsAreTheirTunedFixedPoint) {
  ExpectShippedIsTheFixedPoint("sgalign-inv-pose-fit", model::kInvariantModelVariant, 10,
                               /*recorded_before_shipping=*/true, "shipped");
}

// The global mosaic's evidence bar (PoseGraphConfig::min_consistent_pairs): the smallest grid
// value at which the batch of 200 validation sub-scenes of 10 rooms keeps no edge between two
// rooms in either frame setting (`sgalign eval --tasks mosaicking --split val --settings
// moved|same_frame --mosaic-batch 200`, docs/tune/mosaic-val-*.json; docs/mosaicking.md).
TEST(ShippedThresholds, TheMosaicEvidenceBarIsTheSmallestThatKeepsValidationRoomsApart) {
  int chosen = 0;
  for (const char* setting : {"mosaic-val-moved", "mosaic-val-same-frame"}) {
    const nlohmann::json t = ReadTuned(setting);
    ASSERT_TRUE(t.contains("mosaicking")) << setting;
    const nlohmann::json& m = t["mosaicking"];
    EXPECT_EQ(m.value("split", ""), "val") << setting;
    ASSERT_TRUE(m.contains("batch")) << setting;
    const nlohmann::json& fewest = m["batch"]["fewest_pairs_without_cross_room_edges"];
    ASSERT_TRUE(fewest.is_number_integer()) << setting;
    chosen = std::max(chosen, fewest.get<int>());
    EXPECT_EQ(m["batch"]["configured"]["cross_room_edges_kept"].get<int>(), 0) << setting;
  }
  EXPECT_EQ(PoseGraphConfig().min_consistent_pairs, chosen);
}

}  // namespace
}  // namespace sgalign
