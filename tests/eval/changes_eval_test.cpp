// The change-detection evaluation (changes_eval.h) on a generated tiny benchmark, with a pipeline
// whose registration is the ground truth: the scoring against 3RScan.json is what is tested (the
// truth's counts, the classes right under an exact frame, the report's sections), not a model.
#include "sgalign/eval/changes_eval.h"

#include <unistd.h>

#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/generator/benchmark_generator.h"
#include "tests/support/pair_only_pipeline.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

// Register answers each rescan's true transform (3RScan.json); Align ranks nothing.
class OracleRegistration final : public PairOnlyPipeline {
 public:
  explicit OracleRegistration(std::map<std::string, Eigen::Matrix4f> truth)
      : truth_(std::move(truth)) {}
  StatusOr<AlignResult> Align(const SceneGraph&, const SceneGraph&,
                              const AlignOptions&) const override {
    return AlignResult{};
  }
  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph&,
                                        const RegisterOptions&) const override {
    RegistrationResult r;
    const auto it = truth_.find(source.scene_id);
    if (it == truth_.end()) {
      r.failure_reason = "not a rescan";
      return r;
    }
    r.success = true;
    r.transform = it->second;
    return r;
  }

 private:
  std::map<std::string, Eigen::Matrix4f> truth_;
};

TEST(ChangesEvalTest, ScoresEveryRescanOfTheSplitAgainstItsTruth) {
  const fs::path dir =
      fs::temp_directory_path() / ("sgalign-changes-eval-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() { fs::remove_all(dir); }
  } cleanup{dir};
  auto preset = generator::PresetConfig("tiny", 3);
  ASSERT_TRUE(preset.ok());
  preset->threads = 1;
  ASSERT_TRUE(generator::GenerateBenchmark(*preset, dir / "bench").ok());
  auto index = LoadScanIndex(dir / "bench");
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  std::map<std::string, Eigen::Matrix4f> truth;
  int rescans = 0;
  int moved = 0, removed = 0, added = 0, relabelled = 0;
  for (const ScanIndexEntry& e : *index) {
    if (e.split != "test") continue;
    for (const RescanInfo& r : e.rescans) {
      truth[r.scan_id] = r.to_reference;
      ++rescans;
      moved += static_cast<int>(r.moved.size());
      removed += static_cast<int>(r.removed.size());
      added += static_cast<int>(r.added.size());
      relabelled += static_cast<int>(r.relabelled.size());
    }
  }
  ASSERT_GT(rescans, 0);
  const OracleRegistration pipeline(truth);

  ChangesEvalConfig config;
  config.split = "test";
  config.threads = 2;
  config.grid = {config.options.config};
  config.grid[0].refine_rounds = 0;
  auto result = EvaluateChanges(dir / "bench", pipeline, config);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_EQ(static_cast<int>(result->rescans.size()), rescans);
  for (const RescanRecord& r : result->rescans) {
    EXPECT_TRUE(r.registered);
    EXPECT_LT(r.rre_deg, 1e-3);
    EXPECT_LT(r.rte_cm, 1e-3);
  }
  const auto& classes = result->scores.classes;
  ASSERT_EQ(classes.size(), 5U);
  const auto at = [&](ChangeClass c) { return classes[static_cast<std::size_t>(c)]; };
  int left_out = 0;
  for (const RescanRecord& r : result->rescans) left_out += r.objects_left_out;
  EXPECT_EQ(left_out, 0);
  EXPECT_EQ(at(ChangeClass::kMoved).truth, moved);
  EXPECT_EQ(at(ChangeClass::kRemoved).truth, removed);
  EXPECT_EQ(at(ChangeClass::kAdded).truth, added);
  EXPECT_EQ(at(ChangeClass::kRelabelled).truth, relabelled);
  // Under the true frame the geometry decides nearly everything.
  for (ChangeClass c :
       {ChangeClass::kUnchanged, ChangeClass::kMoved, ChangeClass::kRemoved, ChangeClass::kAdded}) {
    EXPECT_GE(at(c).f1, 0.8) << ChangeClassName(c);
    EXPECT_LE(at(c).f1_ci[0], at(c).f1);
    EXPECT_GE(at(c).f1_ci[1], at(c).f1);
  }
  ASSERT_EQ(result->grid.size(), 1U);
  EXPECT_EQ(result->grid[0].config.refine_rounds, 0);

  nlohmann::json report;
  report["changes"] = ChangesJson(*result);
  EXPECT_EQ(report["changes"]["rescans"], rescans);
  EXPECT_EQ(report["changes"]["classes"]["moved"]["truth"], moved);
  const std::string md = RenderChangesMarkdown(report);
  EXPECT_NE(md.find("## Change detection"), std::string::npos);
  EXPECT_NE(md.find("| relabelled |"), std::string::npos);
  EXPECT_NE(md.find("refine_rounds = 0"), std::string::npos) << md;

  ChangesEvalConfig bad = config;
  bad.grid[0].agreement_tau = -1.F;
  EXPECT_EQ(EvaluateChanges(dir / "bench", pipeline, bad).status().code(),
            StatusCode::kInvalidArgument);
  bad = config;
  bad.split = "nowhere";
  EXPECT_FALSE(EvaluateChanges(dir / "bench", pipeline, bad).ok());
}

}  // namespace
}  // namespace sgalign
