// The node-matching evaluation of `sgalign eval` on a generated tiny benchmark with a randomly
// initialised model: what is counted, which numbers depend on the frame, the report's layout.
#include "sgalign/eval/node_matching_eval.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include "sgalign/eval/report.h"
#include "sgalign/eval/verified_matching_metrics.h"
#include "sgalign/model/random_init.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign {
namespace {

using model::Modalities;
using model::Modality;

class NodeMatchingEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto& bench = testing::TinyBenchmark::Get();
    ASSERT_TRUE(bench.ok());
    root_ = bench.root();
    auto train = LoadBenchmarkSplit(root_, "train");
    ASSERT_TRUE(train.ok()) << train.status().ToString();
    auto vocab = AttributeVocabulary::Build(train->subscenes, VocabularyMode::kKindQualified);
    ASSERT_TRUE(vocab.ok()) << vocab.status().ToString();
    vocab_ = std::move(vocab).value();
    model::RandomInitOptions init;
    init.seed = 5;
    init.vocab_size = vocab_.size();
    init.num_points = 64;
    auto m = model::SgalignerModel::FromWeights(model::RandomInitWeights(init));
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    model_ = std::move(m).value();
    evaluated_.name = "random";
    evaluated_.model = model_.get();
    evaluated_.vocabulary = &vocab_;
    evaluated_.features.num_points = 64;
  }

  std::vector<NodeMatchingCell> Evaluate(const NodeMatchingEvalConfig& config) {
    auto cells = EvaluateNodeMatching(root_, evaluated_, config);
    EXPECT_TRUE(cells.ok()) << cells.status().ToString();
    return cells.ok() ? *cells : std::vector<NodeMatchingCell>{};
  }

  std::filesystem::path root_;
  AttributeVocabulary vocab_;
  std::unique_ptr<model::SgalignerModel> model_;
  EvaluatedModel evaluated_;
};

TEST_F(NodeMatchingEvalTest, EveryPairOfTheSplitIsCountedOnceInEveryCellAndOverlapRange) {
  NodeMatchingEvalConfig config;
  config.settings = {FrameSetting::kSameFrame};
  const auto cells = Evaluate(config);
  ASSERT_EQ(cells.size(), 4U);  // P, P+S, P+S+R, all
  auto test = LoadBenchmarkSplit(root_, "test");
  ASSERT_TRUE(test.ok());
  ASSERT_FALSE(test->pairs.empty());
  for (const NodeMatchingCell& c : cells) {
    EXPECT_EQ(c.overall.pairs + c.skipped_pairs, static_cast<int>(test->pairs.size()));
    EXPECT_GT(c.overall.anchors, c.overall.pairs - 1);
    EXPECT_EQ(c.overall.anchors, cells[0].overall.anchors);
    int binned = 0;
    for (const auto& bin : c.per_overlap) binned += bin.pairs;
    EXPECT_EQ(binned, c.overall.pairs);  // every generated pair overlaps by 10 % or more
    EXPECT_GT(c.overall.mrr, 0.0);
    EXPECT_LE(c.overall.mrr, 1.0);
    EXPECT_LE(c.overall.hits[0], c.overall.hits[4]);
  }
  EXPECT_EQ(cells[0].modalities, Modalities::Of(Modality::kObject));
  EXPECT_EQ(cells[3].modalities, Modalities::All());
}

TEST_F(NodeMatchingEvalTest, MovingTheScenesChangesPointFeaturesButNotTheSemanticOnes) {
  const Modalities semantic = Modalities::Of(Modality::kRelationship).With(Modality::kAttribute);
  const Modalities points = Modalities::Of(Modality::kObject);
  NodeMatchingEvalConfig config;
  config.modality_sets = {semantic, points};
  const auto cells = Evaluate(config);
  ASSERT_EQ(cells.size(), 4U);  // same frame x 2, moved x 2
  ASSERT_EQ(cells[0].setting, FrameSetting::kSameFrame);
  ASSERT_EQ(cells[2].setting, FrameSetting::kMoved);
  // R and A do not see coordinates: identical rankings in both settings.
  EXPECT_EQ(cells[0].overall.anchors, cells[2].overall.anchors);
  EXPECT_DOUBLE_EQ(cells[0].overall.mrr, cells[2].overall.mrr);
  EXPECT_DOUBLE_EQ(cells[0].overall.hits[0], cells[2].overall.hits[0]);
  // The object encoder sees points minus the source centre, in world coordinates: moving each
  // sub-scene by its own transform changes what it computes.
  EXPECT_NE(cells[1].overall.mrr, cells[3].overall.mrr);
}

TEST_F(NodeMatchingEvalTest, NoiseSetsAreEvaluatedOnTheirOwnGraphs) {
  NodeMatchingEvalConfig config;
  config.sets = {GraphSet::kGroundTruth, GraphSet::kObjectsRemoved};
  config.settings = {FrameSetting::kSameFrame};
  config.modality_sets = {Modalities::All()};
  const auto cells = Evaluate(config);
  ASSERT_EQ(cells.size(), 2U);
  EXPECT_EQ(cells[0].set, GraphSet::kGroundTruth);
  EXPECT_EQ(cells[1].set, GraphSet::kObjectsRemoved);
  // Objects removed from the graphs take their anchors with them.
  EXPECT_LT(cells[1].overall.anchors, cells[0].overall.anchors);
}

TEST_F(NodeMatchingEvalTest, ReportJsonNamesTaskSettingSetModalitiesAndMarkdownShowsItsValues) {
  NodeMatchingEvalConfig config;
  config.settings = {FrameSetting::kSameFrame};
  const auto cells = Evaluate(config);
  ASSERT_EQ(cells.size(), 4U);
  nlohmann::json report;
  report["meta"] = {{"preset", "tiny"}};
  report["node_matching"] = NodeMatchingJson(cells);
  const nlohmann::json& all = report["node_matching"]["same_frame"]["gt"]["all"];
  ASSERT_TRUE(all.is_object()) << report.dump(1);
  EXPECT_DOUBLE_EQ(all["mrr"].get<double>(), cells[3].overall.mrr);
  EXPECT_DOUBLE_EQ(all["hits@1_ref_only"].get<double>(), cells[3].overall.hits_ref_only[0]);
  EXPECT_TRUE(report["node_matching"]["same_frame"]["gt"].contains("P+S+R"));
  EXPECT_EQ(all["per_overlap"].size(), kOverlapBins.size());
  // The verified ranking and the assignment next to the paper's metrics.
  EXPECT_DOUBLE_EQ(all["verified"]["mrr"].get<double>(), cells[3].verified.mrr);
  EXPECT_GT(cells[3].verified.mrr, 0.0);
  EXPECT_LE(cells[3].verified.mrr, 1.0);
  EXPECT_DOUBLE_EQ(all["assignment"]["f1"].get<double>(), cells[3].assignment.f1);
  EXPECT_GT(cells[3].assignment.precision, 0.0);
  EXPECT_LE(cells[3].assignment.correct, cells[3].assignment.assigned);
  EXPECT_LE(cells[3].assignment.correct, cells[3].assignment.anchors);
  EXPECT_TRUE(all["assignment_variants"]["plain"]["hungarian"].contains("0.40"));
  EXPECT_TRUE(all["assignment_variants"]["verified"]["mutual_nn"].contains("0.40"));
  // Per room, each figure's sums, pooled back to the figure (what a paired comparison of two
  // reports resamples, scripts/compare-pipelines.py).
  const auto pooled = [](const nlohmann::json& by_room, const char* figure) {
    double value = 0.0;
    double weight = 0.0;
    for (const auto& [room, sums] : by_room.items()) {
      value += sums[figure][0].get<double>();
      weight += sums[figure][1].get<double>();
    }
    return weight > 0.0 ? value / weight : -1.0;
  };
  ASSERT_FALSE(all["verified"]["by_room"].empty());
  EXPECT_NEAR(pooled(all["verified"]["by_room"], "rr"), cells[3].verified.mrr, 1e-12);
  EXPECT_NEAR(pooled(all["verified"]["by_room"], "hits@1"), cells[3].verified.hits[0], 1e-12);
  EXPECT_NEAR(pooled(all["assignment"]["by_room"], "f1"), cells[3].assignment.f1, 1e-12);

  const ReportSectionRenderer sections[] = {RenderNodeMatchingMarkdown};
  const std::string md = RenderReportMarkdown(report, sections);
  EXPECT_NE(md.find("**preset**: `tiny`"), std::string::npos);
  EXPECT_NE(md.find("## Node matching"), std::string::npos);
  // Each MRR and Hits@1 with its 95 % interval by room, which holds the figure.
  const Interval ci = cells[3].overall.mrr_ci;
  EXPECT_LE(ci[0], cells[3].overall.mrr);
  EXPECT_GE(ci[1], cells[3].overall.mrr);
  EXPECT_LE(cells[3].overall.hits1_ci[0], cells[3].overall.hits[0]);
  EXPECT_GE(cells[3].overall.hits1_ci[1], cells[3].overall.hits[0]);
  EXPECT_EQ(all["mrr_ci"].size(), 2U);
  EXPECT_NE(md.find(fmt::format("| SGAligner (all) | {:.3f} [{:.3f}, {:.3f}] |",
                                cells[3].overall.mrr, ci[0], ci[1])),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("Geometric verification"), std::string::npos);
  EXPECT_NE(md.find("| verified | hungarian | 0.40 |"), std::string::npos);
  EXPECT_EQ(md.find("Moved"), std::string::npos);  // no moved cells, no moved section
}

// The report measures the code users run: its 'refined' entries are the pipeline's Align, the
// same as calling it on the pair directly.
TEST_F(NodeMatchingEvalTest, TheReportsPipelineEntriesAreThePipelinesAlignOfEachPair) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("sgalign-eval-pipeline-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(vocab_.Save(dir / "attributes.txt").ok());
  model::RandomInitOptions init;
  init.seed = 5;
  init.vocab_size = vocab_.size();
  init.num_points = 64;
  init.vocabulary = "attributes.txt";
  ASSERT_TRUE(model::WriteRandomInitModel(dir / "model.safetensors", init).ok());
  PipelineConfig pc;
  pc.model_path = (dir / "model.safetensors").string();
  pc.vocabulary_path = (dir / "attributes.txt").string();
  auto pipeline = CreateAlignmentPipeline(pc);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  evaluated_.pipeline = pipeline->get();

  NodeMatchingEvalConfig config;
  config.settings = {FrameSetting::kMoved};
  config.modality_sets = {Modalities::All()};
  config.threads = 1;
  const auto cells = Evaluate(config);
  ASSERT_EQ(cells.size(), 1U);
  ASSERT_TRUE(cells[0].has_refined);

  // The same numbers from Align on every pair, accumulated here.
  auto test = LoadBenchmarkSplit(root_, "test");
  ASSERT_TRUE(test.ok());
  VerifiedRankingAccumulator ranking;
  int refined = 0;
  std::map<std::string, int> chosen;  // the pose search's chosen hypothesis, by origin
  for (const SubscenePair& pair : test->pairs) {
    const SceneGraph src = TransformedSceneGraph(test->subscenes[test->index.at(pair.src_id)],
                                                 test->moved_transforms.at(pair.src_id));
    const SceneGraph ref = TransformedSceneGraph(test->subscenes[test->index.at(pair.ref_id)],
                                                 test->moved_transforms.at(pair.ref_id));
    auto src_f = BuildSceneFeatures(src, vocab_, evaluated_.features);
    auto ref_f = BuildSceneFeatures(ref, vocab_, evaluated_.features);
    if (!src_f.ok() || !ref_f.ok()) continue;
    AlignOptions options = config.align;
    options.top_k = ref_f->num_objects();
    auto r = (*pipeline)->Align(src, ref, options);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    refined += r->refined ? 1 : 0;
    if (r->trace.chosen >= 0) {
      ++chosen[r->trace.hypotheses[static_cast<std::size_t>(r->trace.chosen)].origin];
    }
    // Rows of the features, anchors by id, the ranking by Align's candidates.
    std::map<std::int32_t, int> src_row;
    std::map<std::int32_t, int> ref_row;
    for (int i = 0; i < src_f->num_objects(); ++i) src_row[src_f->object_ids[i]] = i;
    for (int j = 0; j < ref_f->num_objects(); ++j) ref_row[ref_f->object_ids[j]] = j;
    std::vector<std::array<int, 2>> anchors;
    for (std::int32_t id : pair.anchor_ids) {
      if (src_row.count(id) && ref_row.count(id)) anchors.push_back({src_row[id], ref_row[id]});
    }
    if (anchors.empty()) continue;
    VerifiedMatching m;
    m.verified = r->verified;
    m.ranking.resize(static_cast<std::size_t>(src_f->num_objects()));
    for (const NodeMatch& match : r->matches) {
      for (const MatchCandidate& c : match.candidates) {
        m.ranking[static_cast<std::size_t>(src_row[match.src_id])].push_back(
            {ref_row[c.ref_id], c.score, 0.F, c.consistent, 0.F});
      }
    }
    ranking.AddPair(m, anchors, "room");
  }
  const VerifiedRankingMetrics direct = ranking.Finish();
  EXPECT_EQ(cells[0].refined.anchors, direct.anchors);
  EXPECT_DOUBLE_EQ(cells[0].refined.mrr, direct.mrr);
  EXPECT_DOUBLE_EQ(cells[0].refined.hits[0], direct.hits[0]);
  EXPECT_EQ(cells[0].refined_pairs, refined);
  EXPECT_EQ(cells[0].chosen_origins, chosen);
  std::filesystem::remove_all(dir);
}

TEST(OverlapBinTest, BinsFollowThePapersRanges) {
  EXPECT_EQ(OverlapBin(0.05), -1);
  EXPECT_EQ(OverlapBin(0.10), 0);
  EXPECT_EQ(OverlapBin(0.299), 0);
  EXPECT_EQ(OverlapBin(0.30), 1);
  EXPECT_EQ(OverlapBin(0.45), 2);
  EXPECT_EQ(OverlapBin(0.55), 3);
  EXPECT_EQ(OverlapBin(0.60), 4);
  EXPECT_EQ(OverlapBin(0.90), 4);
}

}  // namespace
}  // namespace sgalign
