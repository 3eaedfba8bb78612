#include "sgalign/eval/geometry_eval.h"

#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/generator/benchmark_generator.h"
#include "sgalign/model/random_init.h"
#include "sgalign/preprocess/attribute_vocabulary.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

// A generated "tiny" benchmark (one thread) in a temporary folder of its own, removed with it.
struct TinyBenchmark {
  explicit TinyBenchmark(const std::string& name)
      : dir(fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
  }
  ~TinyBenchmark() { fs::remove_all(dir); }
  TinyBenchmark(const TinyBenchmark&) = delete;
  TinyBenchmark& operator=(const TinyBenchmark&) = delete;
  Status Generate(std::uint64_t seed) const {
    auto preset = generator::PresetConfig("tiny", seed);
    if (!preset.ok()) return preset.status();
    preset->threads = 1;
    return generator::GenerateBenchmark(*preset, bench()).status();
  }
  fs::path bench() const { return dir / "bench"; }
  fs::path dir;
};

TEST(ScoreOverlapDecisions, CountsAPairAsOverlappingOnlyStrictlyAboveTheThreshold) {
  const std::vector<float> values = {0.9F, 0.5F, 0.3F, 0.1F};
  const std::vector<std::uint8_t> labels = {1, 0, 1, 0};
  const auto at_04 = ScoreOverlapDecisions(values, labels, 0.4F);
  ASSERT_TRUE(at_04.ok());
  EXPECT_EQ(at_04->true_positives, 1);
  EXPECT_EQ(at_04->false_positives, 1);
  EXPECT_EQ(at_04->false_negatives, 1);
  EXPECT_EQ(at_04->true_negatives, 1);
  EXPECT_DOUBLE_EQ(at_04->precision, 0.5);
  EXPECT_DOUBLE_EQ(at_04->recall, 0.5);
  EXPECT_DOUBLE_EQ(at_04->f1, 0.5);
  // 0.5 is not above 0.5: the non-overlapping pair at 0.5 is no longer a false positive.
  const auto at_05 = ScoreOverlapDecisions(values, labels, 0.5F);
  ASSERT_TRUE(at_05.ok());
  EXPECT_DOUBLE_EQ(at_05->precision, 1.0);
  EXPECT_DOUBLE_EQ(at_05->recall, 0.5);
  EXPECT_NEAR(at_05->f1, 2.0 / 3.0, 1e-12);
}

TEST(ScoreOverlapDecisions, AMethodThatNeverSaysOverlappingScoresZero) {
  const std::vector<float> values = {0.1F, 0.2F};
  const std::vector<std::uint8_t> labels = {1, 0};
  const auto m = ScoreOverlapDecisions(values, labels, 0.5F);
  ASSERT_TRUE(m.ok());
  EXPECT_DOUBLE_EQ(m->precision, 0.0);
  EXPECT_DOUBLE_EQ(m->recall, 0.0);
  EXPECT_DOUBLE_EQ(m->f1, 0.0);
}

TEST(ScoreOverlapDecisions, MismatchedSizesAreAnInvalidArgument) {
  const std::vector<float> values = {0.1F, 0.2F};
  const std::vector<std::uint8_t> labels = {1};
  EXPECT_EQ(ScoreOverlapDecisions(values, labels, 0.F).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(PrecisionRecallCurve(values, labels).status().code(), StatusCode::kInvalidArgument);
}

TEST(PrecisionRecallCurve, HasOnePointPerDistinctValueAndTiesEnterTogether) {
  const std::vector<float> values = {0.8F, 0.1F, 0.9F, 0.8F};
  const std::vector<std::uint8_t> labels = {0, 0, 1, 1};
  const auto curve = PrecisionRecallCurve(values, labels);
  ASSERT_TRUE(curve.ok());
  ASSERT_EQ(curve->size(), 3U);
  EXPECT_FLOAT_EQ((*curve)[0].min_value, 0.9F);
  EXPECT_DOUBLE_EQ((*curve)[0].precision, 1.0);
  EXPECT_DOUBLE_EQ((*curve)[0].recall, 0.5);
  EXPECT_FLOAT_EQ((*curve)[1].min_value, 0.8F);
  EXPECT_NEAR((*curve)[1].precision, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ((*curve)[1].recall, 1.0);
  EXPECT_FLOAT_EQ((*curve)[2].min_value, 0.1F);
  EXPECT_DOUBLE_EQ((*curve)[2].precision, 0.5);
  // AP = 0.5 * 1 + 0.5 * 2/3 + 0 * 0.5.
  EXPECT_NEAR(AveragePrecision(*curve), 0.5 + 1.0 / 3.0, 1e-12);
}

TEST(PrecisionRecallCurve, APerfectSeparationHasAveragePrecisionOne) {
  const std::vector<float> values = {0.9F, 0.7F, 0.2F, 0.1F};
  const std::vector<std::uint8_t> labels = {1, 1, 0, 0};
  const auto curve = PrecisionRecallCurve(values, labels);
  ASSERT_TRUE(curve.ok());
  EXPECT_DOUBLE_EQ(AveragePrecision(*curve), 1.0);
}

TEST(RegistrationOverlapRange, BinsThePaperRangesInPercent) {
  EXPECT_EQ(RegistrationOverlapRange(0.05), -1);
  EXPECT_EQ(RegistrationOverlapRange(0.10), 0);
  EXPECT_EQ(RegistrationOverlapRange(0.29), 0);
  EXPECT_EQ(RegistrationOverlapRange(0.30), 1);
  EXPECT_EQ(RegistrationOverlapRange(0.59), 1);
  EXPECT_EQ(RegistrationOverlapRange(0.60), 2);
  EXPECT_EQ(RegistrationOverlapRange(0.90), 2);
}

TEST(ValidateGeometryEvalConfig, RejectsAConfigurationThatCannotRun) {
  GeometryEvalConfig c;
  EXPECT_TRUE(ValidateGeometryEvalConfig(c).ok());
  c.same_frame = false;
  c.moved = false;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c = {};
  c.top_k = {0};
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c = {};
  c.threads = 0;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c = {};
  c.registration_config.ransac.inlier_threshold = 0.F;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  // The full-cloud baseline may be left out of an overlap check on its own only.
  c = {};
  c.full_cloud_baseline = false;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c.registration = false;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c.mosaicking = false;
  EXPECT_TRUE(ValidateGeometryEvalConfig(c).ok());
  // ... or of the pipeline's verified registration alone (the tuning command's evaluation).
  c.registration = true;
  c.anchors = false;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);  // top_k left
  c.top_k = {};
  EXPECT_TRUE(ValidateGeometryEvalConfig(c).ok());
  c.verified = false;  // then nothing is registered
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
  c = {};
  c.min_fitness = 1.5F;
  EXPECT_EQ(ValidateGeometryEvalConfig(c).code(), StatusCode::kInvalidArgument);
}

// The shipped models as the service pairs them.
StatusOr<std::unique_ptr<AlignmentPipeline>> ShippedPipeline() {
  const fs::path source(SGALIGN_SOURCE_DIR);
  PipelineConfig pc;
  pc.model_path = (source / "models" / "sgalign-inv.safetensors").string();
  pc.refinement_model_path = (source / "models" / "sgaligner.safetensors").string();
  pc.vocabulary_path = (source / "data" / "vocab" / "attributes-v1.txt").string();
  return CreateAlignmentPipeline(pc);
}

// The pipeline's verified registration alone (no descriptors, no baseline), 3 pairs, both frame
// settings.
GeometryEvalConfig VerifiedRegistrationOnly() {
  GeometryEvalConfig config;
  config.overlap_check = false;
  config.mosaicking = false;
  config.full_cloud_baseline = false;
  config.top_k = {};
  config.anchors = false;
  config.max_pairs = 3;
  return config;
}

// The tuning command evaluates Register once with min_fitness 0 and applies each threshold of
// its grid afterwards to the recorded fitness: that must be Register's own answer at the
// threshold. The shipped models on a generated tiny benchmark, the verified registration alone
// (no descriptors, no baseline), both frame settings.
TEST(EvaluateGeometry, AThresholdOnTheRecordedFitnessIsRegistersAnswerAtThatThreshold) {
  const TinyBenchmark tiny("sgalign-geometry-fitness-test");
  ASSERT_TRUE(tiny.Generate(5).ok());
  auto pipeline = ShippedPipeline();
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  GeometryEvalConfig config = VerifiedRegistrationOnly();
  config.min_fitness = 0.F;
  const auto kept = EvaluateGeometry(tiny.bench(), **pipeline, config);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  constexpr float kThreshold = 0.5F;
  config.min_fitness = kThreshold;
  const auto gated = EvaluateGeometry(tiny.bench(), **pipeline, config);
  ASSERT_TRUE(gated.ok()) << gated.status().ToString();

  ASSERT_EQ(kept->registration.size(), gated->registration.size());
  ASSERT_FALSE(kept->registration.empty());
  int fits = 0;
  for (std::size_t i = 0; i < kept->registration.size(); ++i) {
    const RegistrationRecord& a = kept->registration[i];
    const RegistrationRecord& b = gated->registration[i];
    SCOPED_TRACE(a.src_id + " / " + a.ref_id + (a.moved ? " moved" : " same frame"));
    EXPECT_EQ(a.method, "verified");  // nothing else was asked for
    EXPECT_EQ(a.src_id, b.src_id);
    EXPECT_EQ(a.moved, b.moved);
    EXPECT_FLOAT_EQ(a.fitness, b.fitness);
    EXPECT_EQ(b.success, a.success && a.fitness >= kThreshold);
    if (b.success) {
      EXPECT_EQ(b.metrics.registered, a.metrics.registered);
    }
    fits += a.success ? 1 : 0;
  }
  EXPECT_GT(fits, 0);  // min_fitness 0 keeps the fits: the comparison covers real ones
}

// The report measures the service's code: each "verified" registration record is what the
// pipeline's Register, with the options a service request gets by default, answers for that
// pair in that frame setting (the scenes moved as the evaluation moves them).
TEST(EvaluateGeometry, ItsVerifiedRegistrationIsThePipelinesRegisterOfEachPair) {
  const TinyBenchmark tiny("sgalign-geometry-register-test");
  ASSERT_TRUE(tiny.Generate(5).ok());
  auto pipeline = ShippedPipeline();
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  GeometryEvalConfig config = VerifiedRegistrationOnly();
  const auto result = EvaluateGeometry(tiny.bench(), **pipeline, config);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  auto split = LoadBenchmarkSplit(tiny.bench(), config.split);
  ASSERT_TRUE(split.ok()) << split.status().ToString();
  const auto scene = [&](const std::string& id, bool moved) {
    const SceneGraph& g = split->subscenes[split->index.at(id)];
    return moved ? TransformedSceneGraph(g, split->moved_transforms.at(id)) : g;
  };
  ASSERT_FALSE(result->registration.empty());
  int successes = 0;
  for (const RegistrationRecord& rec : result->registration) {
    SCOPED_TRACE(rec.src_id + " / " + rec.ref_id + (rec.moved ? " moved" : " same frame"));
    ASSERT_EQ(rec.method, "verified");
    const auto r = (*pipeline)->Register(scene(rec.src_id, rec.moved), scene(rec.ref_id, rec.moved),
                                         RegisterOptions{});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(rec.success, r->success);
    EXPECT_EQ(rec.seed, RegistrationSeedName(r->seed));
    EXPECT_EQ(rec.failure_reason, r->failure_reason);
    EXPECT_FLOAT_EQ(rec.fitness, r->fitness);
    EXPECT_EQ(rec.inliers, r->inliers);
    successes += r->success ? 1 : 0;
  }
  EXPECT_GT(successes, 0);  // the comparison covers accepted fits, not only failures
}

// A generated "tiny" benchmark and a randomly initialised model: the model's node matches are
// meaningless, but the ground-truth node matches ("anchors"), the baseline and the true mosaic
// poses have known outcomes, and the report must have every section. One test, because the
// evaluation is the expensive part (each test runs in its own process under CTest).
TEST(EvaluateGeometry, ReportsEverySectionWithTheKnownOutcomesOnATinyBenchmark) {
  const TinyBenchmark tiny("sgalign-geometry-eval-test");
  ASSERT_TRUE(tiny.Generate(3).ok());
  const fs::path& dir = tiny.dir;
  auto split = LoadBenchmarkSplit(tiny.bench(), "test");
  ASSERT_TRUE(split.ok()) << split.status().ToString();
  auto vocab = AttributeVocabulary::Build(split->subscenes, VocabularyMode::kKindQualified);
  ASSERT_TRUE(vocab.ok());
  ASSERT_TRUE(vocab->Save(dir / "attributes.txt").ok());
  model::RandomInitOptions init;
  init.seed = 11;
  init.vocab_size = vocab->size();
  init.vocabulary = "attributes.txt";
  ASSERT_TRUE(model::WriteRandomInitModel(dir / "model.safetensors", init).ok());
  PipelineConfig pc;
  pc.model_path = (dir / "model.safetensors").string();
  pc.vocabulary_path = (dir / "attributes.txt").string();
  auto pipeline = CreateAlignmentPipeline(pc);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();

  GeometryEvalConfig config;
  config.max_pairs = 2;
  config.max_scans = 1;
  // Smaller descriptor support than the defaults, to keep the test quick; the sub-scenes share
  // their overlap's points, so it registers all the same.
  config.registration_config.features.normal_radius = 0.12F;
  config.registration_config.features.feature_radius = 0.18F;
  const auto result = EvaluateGeometry(tiny.bench(), **pipeline, config);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const nlohmann::json r = GeometryEvalJson(*result);

  for (const char* setting : {"same_frame", "moved"}) {
    SCOPED_TRACE(setting);
    // Every method, overall and per overlap range, on the same two pairs.
    for (const char* method : {"k1", "k2", "k3", "verified", "anchors", "full_cloud"}) {
      const nlohmann::json& m = r["registration"][setting][method];
      EXPECT_EQ(m["pairs"].get<int>(), 2) << method;
      EXPECT_GE(m["rr"].get<double>(), 0.0);
      EXPECT_LE(m["rr"].get<double>(), 1.0);
      EXPECT_TRUE(m["per_overlap"].contains("10-30"));
    }
    // Whether the true object matches register two independent, partial captures is the
    // benchmark's question, not this test's; the ground-truth transform M_ref M_src^-1 is
    // checked by the ground-truth mosaic below. RR comes with its interval by room.
    const nlohmann::json& anchors = r["registration"][setting]["anchors"];
    EXPECT_EQ(anchors["pairs"].get<int>(), 2);
    EXPECT_EQ(anchors["rr_ci"].size(), 2U);
    EXPECT_LE(anchors["rr_ci"][0].get<double>(), anchors["rr"].get<double>());
    EXPECT_GE(anchors["rr_ci"][1].get<double>(), anchors["rr"].get<double>());

    // The overlap check: as many non-overlapping pairs as overlapping ones, both methods, the
    // paper's thresholds, times split into embedding and matching.
    const nlohmann::json& o = r["overlap_check"][setting];
    EXPECT_EQ(o["pairs"]["overlapping"].get<int>(), 2);
    EXPECT_EQ(o["pairs"]["non_overlapping"].get<int>(), 2);
    EXPECT_TRUE(o["sgaligner"]["thresholds"].contains("0.2"));
    EXPECT_TRUE(o["sgaligner"]["thresholds"].contains("0.4"));
    EXPECT_TRUE(o["full_cloud"]["thresholds"].contains("0.05"));
    EXPECT_GT(o["sgaligner"]["ms_per_pair"]["embedding"].get<double>(), 0.0);
    EXPECT_GT(o["full_cloud"]["ms_per_pair"]["total"].get<double>(), 0.0);
    // The verified decision is a third method: its own P/R/F1, the curve over the coverage.
    std::ostringstream coverage;  // the key of the pipeline's min_coverage, as "%g" writes it
    coverage << AlignOptions{}.min_coverage;
    EXPECT_TRUE(o["verified"]["thresholds"].contains(coverage.str())) << coverage.str();
    const double vp = o["verified"]["decision"]["precision"].get<double>();
    EXPECT_GE(vp, 0.0);
    EXPECT_LE(vp, 1.0);
    EXPECT_GT(o["verified"]["ms_per_pair"]["total"].get<double>(), 0.0);
    EXPECT_TRUE(o["verified"].contains("curve"));

    // Mosaics: merging with the true poses puts every sub-scene point on the scan's surface,
    // within the spacing of an independent capture's samples (a few centimetres).
    for (const char* method : {"sgaligner", "full_cloud", "ground_truth"}) {
      EXPECT_EQ(r["mosaicking"][setting][method]["scans"].get<int>(), 1) << method;
    }
    const nlohmann::json& truth = r["mosaicking"][setting]["ground_truth"];
    EXPECT_EQ(truth["placed"].get<int>(), truth["subscenes"].get<int>());
    EXPECT_LT(truth["acc"].get<double>(), 0.05);
    EXPECT_GT(truth["precision"].get<double>(), 0.95);
    EXPECT_GT(truth["recall"].get<double>(), 0.0);
  }

  // Per-pair records carry the times the speed comparison needs.
  int node = 0;
  int full = 0;
  for (const RegistrationRecord& rec : result->registration) {
    if (rec.method == "k2") {
      ++node;
      EXPECT_GT(rec.align_ms, 0.0);
      EXPECT_GT(rec.registration_ms, 0.0);
    }
    if (rec.method == "full_cloud") {
      ++full;
      EXPECT_EQ(rec.align_ms, 0.0);
      EXPECT_GT(rec.registration_ms, 0.0);
    }
  }
  EXPECT_EQ(node, 4);  // 2 pairs x 2 settings
  EXPECT_EQ(full, 4);

  // The markdown has a table for every task and setting, named after the report's meta.
  nlohmann::json report = r;
  report["meta"] = {
      {"command", "sgalign eval bench"}, {"preset", "tiny"}, {"seed", "3"}, {"machine", "test"}};
  const std::string md = RenderGeometryMarkdown(report);
  for (const char* heading : {"### Overlap check (same frame)", "### Overlap check (moved)",
                              "### Registration (same frame)", "### Registration (moved)",
                              "### Mosaicking (same frame)", "### Mosaicking (moved)"}) {
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(md.find("| SGAligner, K = 2 | all | 2 |"), std::string::npos);
  EXPECT_NE(md.find("preset tiny, seed 3"), std::string::npos);
}

}  // namespace
}  // namespace sgalign
