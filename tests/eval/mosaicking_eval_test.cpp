// The mosaicking evaluation (mosaicking_eval.h) on a generated tiny benchmark with an oracle
// pipeline: registrations within a scan are the truth with many consistent object pairs, and
// every pair of sub-scenes of two different rooms "registers" as look-alike rooms do (few pairs,
// wrong but mutually consistent transforms). What is tested is the counting of the batch of many
// rooms and of the evidence grid, and that the shipped bar keeps the rooms apart.
#include "sgalign/eval/mosaicking_eval.h"

#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/generator/generated_benchmark.h"
#include "tests/support/pair_only_pipeline.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

std::string ScanOf(const std::string& id) { return id.substr(0, id.rfind('_')); }

class OracleMosaics final : public PairOnlyPipeline {
 public:
  explicit OracleMosaics(const BenchmarkSplit& split) : split_(split) {}
  StatusOr<AlignResult> Align(const SceneGraph&, const SceneGraph&,
                              const AlignOptions&) const override {
    return AlignResult{};
  }
  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions&) const override {
    RegistrationResult r;
    const std::string& s = source.scene_id;
    const std::string& t = reference.scene_id;
    const Eigen::Matrix4f to_ref =
        split_.moved_transforms.at(t) * InverseRigidTransform(split_.moved_transforms.at(s));
    int pairs = 10;
    if (RoomOf(split_, s) != RoomOf(split_, t)) {
      // Look-alike rooms: the rooms' frames turned by a quarter turn, the same for every pair.
      r.transform = split_.moved_transforms.at(t) * YawTranslationTransform(1.5708F, {}) *
                    InverseRigidTransform(split_.moved_transforms.at(s));
      pairs = 3;
    } else if (ScanOf(s) == ScanOf(t)) {
      r.transform = to_ref;
    } else {
      r.failure_reason = "another scan of the room";
      return r;
    }
    r.success = true;
    r.inliers = 100;
    for (int k = 0; k < pairs; ++k) r.matches_used.push_back({k + 1, {{k + 1, 0.9F, true}}, false});
    return r;
  }
  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                         const MosaicOptions&) const override {
    MosaicScreening out;
    for (int a = 0; a < static_cast<int>(scenes.size()); ++a) {
      for (int b = a + 1; b < static_cast<int>(scenes.size()); ++b)
        out.pairs.candidates.push_back({a, b, 0.9F});
    }
    out.pairs.screened_pairs = static_cast<std::int64_t>(out.pairs.candidates.size());
    return out;
  }
  StatusOr<MosaicResult> CombineMosaic(int n, std::vector<MosaicEdge> edges,
                                       const MosaicOptions& options,
                                       std::span<const Eigen::Vector3f> centres) const override {
    if (options.method == MosaicMethod::kToOrigin)
      return CombineToOrigin(n, edges, options.origin_index);
    return CombineGlobal(n, edges, options.origin_index, options.pose_graph, centres);
  }

 private:
  const BenchmarkSplit& split_;
};

TEST(MosaickingEvalTest, TheBatchOfManyRoomsCountsEdgesBetweenRoomsAndTheBarKeepsThemApart) {
  const auto& bench = testing::TinyBenchmark::Get(3);
  ASSERT_TRUE(bench.ok());
  const fs::path root = bench.root();
  auto split = LoadBenchmarkSplit(root, "val");
  ASSERT_TRUE(split.ok()) << split.status().ToString();
  const OracleMosaics pipeline(*split);

  MosaickingEvalConfig config;
  config.split = "val";
  config.batch_subscenes = 1000;  // every evaluated sub-scene
  auto r = EvaluateMosaicking(root, pipeline, config);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->batch.has_value());
  const MosaicBatchRecord& b = *r->batch;
  ASSERT_GE(b.rooms, 2) << "the tiny benchmark's validation split needs two rooms";
  EXPECT_EQ(b.candidates, b.subscenes * (b.subscenes - 1) / 2);
  EXPECT_GT(b.cross_room_registered, 0);
  ASSERT_EQ(b.grid.size(), kConsistentPairsGrid.size());
  // Without the bar the look-alike registrations join the rooms; with the shipped one they never
  // do, and every scan's sub-scenes sit exactly where their scan's first puts them.
  EXPECT_EQ(b.grid.front().min_consistent_pairs, 0);
  EXPECT_GT(b.grid.front().cross_room_kept, 0);
  EXPECT_GE(b.grid.front().max_rooms_in_component, 2);
  EXPECT_EQ(b.configured.min_consistent_pairs, PoseGraphConfig().min_consistent_pairs);
  EXPECT_EQ(b.configured.cross_room_kept, 0);
  EXPECT_EQ(b.configured.mixed_components, 0);
  EXPECT_EQ(b.configured.max_rooms_in_component, 1);
  EXPECT_GT(b.configured.scan_members, 0);
  EXPECT_EQ(b.configured.scan_within, b.configured.scan_members);
  // The per-scan mosaics see no other room: every grid value places every sub-scene exactly.
  ASSERT_FALSE(r->scans.empty());
  for (const MosaicScanRecord& s : r->scans) {
    ASSERT_EQ(s.evidence_grid.size(), kConsistentPairsGrid.size());
    for (const EvidenceCell& cell : s.evidence_grid)
      EXPECT_EQ(cell.within_target, s.subscenes) << s.scan_id << " " << cell.min_consistent_pairs;
  }
  // Within a scan every pair registers exactly, so a wrong edge has two paths of right edges
  // beside it wherever the scan has four sub-scenes or more, and the combination rejects each
  // such edge; in a scan of three, the single loop cannot tell which edge is the wrong one.
  int identifiable = 0;
  for (const MosaicScanRecord& s : r->scans) {
    for (const MosaicRunRecord& run : s.runs) {
      if (run.method != "global_corrupted") continue;
      EXPECT_LE(run.corrupted_identifiable, run.corrupted) << s.scan_id;
      EXPECT_EQ(run.identifiable_rejected, run.corrupted_identifiable) << s.scan_id;
      EXPECT_EQ(run.corrupted_identifiable, s.subscenes >= 4 ? run.corrupted : 0) << s.scan_id;
      identifiable += run.corrupted_identifiable;
    }
  }
  EXPECT_GT(identifiable, 0);
  const nlohmann::json j = MosaickingJson(*r);
  EXPECT_EQ(j["batch"]["configured"]["cross_room_edges_kept"].get<int>(), 0);
  EXPECT_TRUE(j["batch"]["fewest_pairs_without_cross_room_edges"].is_number_integer());
  EXPECT_EQ(j["evidence_grid"].size(), kConsistentPairsGrid.size());
}

}  // namespace
}  // namespace sgalign
