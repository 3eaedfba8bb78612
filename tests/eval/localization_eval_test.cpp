// The localisation evaluation (localization_eval.h) on a generated tiny benchmark, with a pipeline
// that knows the answers: Align ranks each source object's own id first, Register returns the true
// pose of the source as it was given. What is tested is the evaluation: the pairs of each of
// Table 7's scenarios, their frames and ground truth, the anchors and the report's sections.
#include "sgalign/eval/localization_eval.h"

#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/generator/benchmark_generator.h"
#include "tests/support/pair_only_pipeline.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix4f Inverse(const Eigen::Matrix4f& t) {
  Eigen::Matrix4f out = Eigen::Matrix4f::Identity();
  out.topLeftCorner<3, 3>() = t.topLeftCorner<3, 3>().transpose();
  out.topRightCorner<3, 1>() = -out.topLeftCorner<3, 3>() * t.topRightCorner<3, 1>();
  return out;
}

// The first point of the first object that has one (zero when none has).
Eigen::Vector3f FirstPoint(const SceneGraph& g) {
  for (const SceneObject& o : g.objects) {
    if (!o.points.xyz.empty()) return o.points.xyz[0];
  }
  return Eigen::Vector3f::Zero();
}

// Every scene the evaluation can use, with its first point and its frame's pose in its room's
// reference scan (the identity for a reference scan and its sub-scenes, the rescan's transform
// for a rescan and its sub-scenes).
struct Known {
  Eigen::Vector3f first_point;
  Eigen::Matrix4f frame = Eigen::Matrix4f::Identity();
};

class Oracle final : public PairOnlyPipeline {
 public:
  Oracle(std::map<std::string, Known> known, std::map<std::string, Eigen::Matrix4f> moved)
      : known_(std::move(known)), moved_(std::move(moved)) {}

  StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                              const AlignOptions&) const override {
    AlignResult r;
    r.verified = true;
    std::set<std::int32_t> ref_ids;
    for (const SceneObject& o : reference.objects) ref_ids.insert(o.id);
    for (const SceneObject& o : source.objects) {
      NodeMatch m;
      m.src_id = o.id;
      if (ref_ids.contains(o.id)) m.candidates.push_back({o.id, 1.F, true});
      for (const std::int32_t id : ref_ids) {
        if (id != o.id) m.candidates.push_back({id, 0.F, false});
      }
      r.matches.push_back(m);
      if (ref_ids.contains(o.id)) r.assignment.push_back({o.id, o.id, 1.F, true});
    }
    r.trace.similarity_matches = r.matches;
    return r;
  }

  // The true pose of the source as given: the evaluation gives it as stored, moved by its moved
  // transform, or mapped by its frame's transform into the reference's; the first point says
  // which.
  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions&) const override {
    RegistrationResult r;
    const auto src = known_.find(source.scene_id);
    const auto ref = known_.find(reference.scene_id);
    if (src == known_.end() || ref == known_.end()) {
      r.failure_reason = "unknown scene";
      return r;
    }
    const Eigen::Vector3f p = FirstPoint(source);
    std::vector<Eigen::Matrix4f> given = {Eigen::Matrix4f::Identity(), src->second.frame};
    if (const auto m = moved_.find(source.scene_id); m != moved_.end()) given.push_back(m->second);
    for (const Eigen::Matrix4f& x : given) {
      const Eigen::Vector3f q =
          x.topLeftCorner<3, 3>() * src->second.first_point + x.topRightCorner<3, 1>();
      if ((q - p).norm() < 1e-4F) {
        r.success = true;
        r.transform = Inverse(ref->second.frame) * src->second.frame * Inverse(x);
        return r;
      }
    }
    r.failure_reason = "a frame the oracle does not know";
    return r;
  }

 private:
  std::map<std::string, Known> known_;
  std::map<std::string, Eigen::Matrix4f> moved_;  // each sub-scene's moved transform
};

TEST(LocalizationEvalTest, EachScenarioLocalisesItsPairsInTheRightFrames) {
  const fs::path dir =
      fs::temp_directory_path() / ("sgalign-localization-eval-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() { fs::remove_all(dir); }
  } cleanup{dir};
  auto preset = generator::PresetConfig("tiny", 3);
  ASSERT_TRUE(preset.ok());
  preset->threads = 1;
  ASSERT_TRUE(generator::GenerateBenchmark(*preset, dir / "bench").ok());
  const fs::path root = dir / "bench";

  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;
  auto split = LoadBenchmarkSplit(root, "test", GraphSet::kGroundTruth, load);
  ASSERT_TRUE(split.ok()) << split.status().ToString();
  auto scans = LoadBenchmarkScans(root, "test", load);
  ASSERT_TRUE(scans.ok()) << scans.status().ToString();
  auto index = LoadScanIndex(root);
  ASSERT_TRUE(index.ok()) << index.status().ToString();

  // Every source the evaluation can give: sub-scenes of reference scans (stored pose the
  // identity), sub-scenes of rescans and whole rescans (stored pose their transform).
  std::map<std::string, Eigen::Matrix4f> to_reference;
  int rescans = 0;
  for (const ScanIndexEntry& e : *index) {
    if (e.split != "test") continue;
    for (const RescanInfo& r : e.rescans) {
      to_reference[r.scan_id] = r.to_reference;
      ++rescans;
    }
  }
  ASSERT_GT(rescans, 0);
  const auto frame_of = [&](const std::string& scan) {
    const auto it = to_reference.find(scan);
    return it == to_reference.end() ? Eigen::Matrix4f::Identity() : it->second;
  };
  std::map<std::string, Known> known;
  for (const SceneGraph& s : split->subscenes) {
    known[s.scene_id] = {FirstPoint(s), frame_of(s.scene_id.substr(0, s.scene_id.rfind('_')))};
  }
  for (const SceneGraph& s : *scans) {
    known[s.scene_id] = {FirstPoint(s), frame_of(s.scene_id)};
  }
  const Oracle oracle(known, {split->moved_transforms.begin(), split->moved_transforms.end()});

  LocalizationEvalConfig config;
  config.split = "test";
  config.threads = 2;
  config.max_subscenes = 4;
  config.options.refinement.enabled = false;
  auto result = EvaluateLocalization(root, oracle, config);
  ASSERT_TRUE(result.ok()) << result.status().ToString();

  std::map<std::pair<LocalizationScenario, bool>, int> pairs;
  for (const LocalizationRecord& r : result->records) {
    ++pairs[{r.scenario, r.moved}];
    SCOPED_TRACE(std::string(LocalizationScenarioName(r.scenario)) + " " + r.subscene_id + " in " +
                 r.map_id + (r.moved ? " moved" : " same frame"));
    EXPECT_FALSE(r.rejected);
    EXPECT_TRUE(r.localized);
    EXPECT_TRUE(r.registered);
    EXPECT_LT(r.rre_deg, 1e-2);
    EXPECT_LT(r.rte_cm, 1e-2);
    ASSERT_FALSE(r.ranks.empty());
    for (const int rank : r.ranks) EXPECT_EQ(rank, 1);
    EXPECT_EQ(r.assigned, r.assigned_correct);
    switch (r.scenario) {
      case LocalizationScenario::kUnchanged:
        EXPECT_EQ(r.map_id + "_", r.subscene_id.substr(0, r.map_id.size() + 1));
        break;
      case LocalizationScenario::kChangedScan:
        EXPECT_TRUE(to_reference.contains(r.subscene_id));
        EXPECT_EQ(r.map_id, r.room);
        break;
      case LocalizationScenario::kChangedLocal:
        EXPECT_GE(r.overlap, 0.1);
        EXPECT_LE(r.overlap, 0.9);
        EXPECT_NE(r.map_id.substr(0, r.map_id.rfind('_')),
                  r.subscene_id.substr(0, r.subscene_id.rfind('_')));
        break;
    }
  }
  using S = LocalizationScenario;
  EXPECT_EQ((pairs[{S::kUnchanged, false}]), 4);
  EXPECT_EQ((pairs[{S::kUnchanged, true}]), 4);
  EXPECT_EQ((pairs[{S::kChangedScan, false}]), rescans);
  EXPECT_EQ((pairs[{S::kChangedScan, true}]), rescans);
  EXPECT_GT((pairs[{S::kChangedLocal, false}]), 0);
  EXPECT_EQ((pairs[{S::kChangedLocal, false}]), (pairs[{S::kChangedLocal, true}]));

  nlohmann::json report;
  report["localization"] = LocalizationJson(*result);
  const nlohmann::json& l = report["localization"];
  EXPECT_EQ(l["subscenes"], 4);
  EXPECT_DOUBLE_EQ(l["moved"]["mrr"].get<double>(), 1.0);
  EXPECT_EQ(l["changed_scan"]["moved"]["pairs"], rescans);
  EXPECT_DOUBLE_EQ(l["changed_scan"]["moved"]["rr"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(l["changed_local"]["same_frame"]["mrr"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(l["changed_local"]["paper"]["mrr"].get<double>(), kPaperChangedLocalMrr);
  const std::string md = RenderLocalizationMarkdown(report);
  EXPECT_NE(md.find("| (ii) rescan on its reference scan | paper (real 3RScan) | 110 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| (iii) local rescan on a local reference | moved |"), std::string::npos);

  // One scenario alone; none at all is refused, and so is an unknown name.
  LocalizationEvalConfig only = config;
  only.scenarios = {S::kChangedScan};
  only.max_rescans = 1;
  auto one = EvaluateLocalization(root, oracle, only);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  EXPECT_EQ(one->records.size(), 2U);
  only.scenarios.clear();
  EXPECT_EQ(EvaluateLocalization(root, oracle, only).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseLocalizationScenario("changed").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(*ParseLocalizationScenario("changed_local"), S::kChangedLocal);
}

}  // namespace
}  // namespace sgalign
