#include "sgalign/pipeline/pipeline.h"

#include <algorithm>
#include <filesystem>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/feature_cache.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

class AlignmentPipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-pipeline-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    auto vocab = AttributeVocabulary::FromTerms(
        {{"color", "white"}, {"color", "brown"}, {"material", "wooden"}});
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 5;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());

    SyntheticRoomConfig room_config;
    room_config.furniture = 20;
    room_ = new SceneGraph(MakeSyntheticRoom(room_config));
    pair_ = new SyntheticPair(MakeSyntheticPair(*room_, room_config.width, {}));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete room_;
    delete pair_;
  }

  static PipelineConfig Config() {
    PipelineConfig c;
    c.model_path = (*dir_ / "model.safetensors").string();
    c.vocabulary_path = (*dir_ / "attributes.txt").string();
    return c;
  }

  static fs::path* dir_;
  static SceneGraph* room_;
  static SyntheticPair* pair_;
};

fs::path* AlignmentPipelineTest::dir_ = nullptr;
SceneGraph* AlignmentPipelineTest::room_ = nullptr;
SyntheticPair* AlignmentPipelineTest::pair_ = nullptr;

TEST_F(AlignmentPipelineTest, AlignReturnsTopKReferenceCandidatesForEveryKeptSourceObject) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  AlignOptions options;
  options.top_k = 3;
  options.verify = false;  // the paper's ranking: by similarity alone
  auto result = (*pipeline)->Align(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_FALSE(result->matches.empty());
  EXPECT_LE(result->matches.size(), pair_->source.objects.size());
  for (const NodeMatch& m : result->matches) {
    EXPECT_NE(pair_->source.FindObject(m.src_id), nullptr);
    ASSERT_EQ(m.candidates.size(), 3U);
    for (std::size_t c = 0; c < m.candidates.size(); ++c) {
      EXPECT_NE(pair_->reference.FindObject(m.candidates[c].ref_id), nullptr);
      if (c > 0) {
        EXPECT_GE(m.candidates[c - 1].score, m.candidates[c].score);
      }
    }
  }
  EXPECT_GE(result->alignment_score, 0.F);
  EXPECT_EQ(result->overlapping, result->alignment_score > options.overlap_threshold);
}

TEST_F(AlignmentPipelineTest, RepeatedScenesArePreprocessedOnce) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  ASSERT_TRUE((*pipeline)->Align(pair_->source, pair_->reference, {}).ok());
  ASSERT_TRUE((*pipeline)->Align(pair_->source, pair_->reference, {}).ok());
  const PipelineCacheStats stats = (*pipeline)->cache_stats();
  EXPECT_EQ(stats.misses, 2U);
  EXPECT_EQ(stats.hits, 2U);
  EXPECT_EQ(stats.entries, 2U);
}

// The answer of an Align call, every figure compared exactly.
void ExpectSameAnswer(const AlignResult& a, const AlignResult& b) {
  EXPECT_EQ(a.alignment_score, b.alignment_score);
  EXPECT_EQ(a.overlapping, b.overlapping);
  EXPECT_EQ(a.verified, b.verified);
  EXPECT_EQ(a.coarse_transform, b.coarse_transform);
  ASSERT_EQ(a.matches.size(), b.matches.size());
  for (std::size_t i = 0; i < a.matches.size(); ++i) {
    EXPECT_EQ(a.matches[i].src_id, b.matches[i].src_id);
    ASSERT_EQ(a.matches[i].candidates.size(), b.matches[i].candidates.size());
    for (std::size_t k = 0; k < a.matches[i].candidates.size(); ++k) {
      EXPECT_EQ(a.matches[i].candidates[k].ref_id, b.matches[i].candidates[k].ref_id);
      EXPECT_EQ(a.matches[i].candidates[k].score, b.matches[i].candidates[k].score);
    }
  }
  ASSERT_EQ(a.assignment.size(), b.assignment.size());
  for (std::size_t i = 0; i < a.assignment.size(); ++i) {
    EXPECT_EQ(a.assignment[i].src_id, b.assignment[i].src_id);
    EXPECT_EQ(a.assignment[i].ref_id, b.assignment[i].ref_id);
  }
}

// Embeddings are kept per scene, origin and modalities: this (world-frame) model sees both
// scenes about the source's centre, so a reference embedded for one source must not be reused
// for another. Every warm answer equals a pipeline's without caches.
TEST_F(AlignmentPipelineTest, CachedEmbeddingsGiveTheAnswerOfAPipelineWithoutCaches) {
  PipelineConfig cold_config = Config();
  cold_config.feature_cache_entries = 0;
  auto cold = CreateAlignmentPipeline(cold_config);
  auto warm = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(cold.ok() && warm.ok());
  const SceneGraph& a = pair_->source;
  const SceneGraph& b = pair_->reference;
  AlignOptions psr;
  psr.modalities = "P,S,R";
  for (const auto& [src, ref, options] :
       {std::tuple{&a, &b, AlignOptions{}}, std::tuple{&b, &a, AlignOptions{}},
        std::tuple{&a, &b, psr}, std::tuple{&b, &b, AlignOptions{}},
        std::tuple{&a, &b, AlignOptions{}}}) {
    auto expected = (*cold)->Align(*src, *ref, options);
    auto got = (*warm)->Align(*src, *ref, options);
    ASSERT_TRUE(expected.ok() && got.ok());
    ExpectSameAnswer(*got, *expected);
  }
}

TEST_F(AlignmentPipelineTest, FingerprintReadsEveryByteAndTakesTheOwnersKeyWhenSet) {
  const SceneGraph& scene = pair_->source;
  const std::uint64_t key = ComputeSceneFingerprint(scene);
  EXPECT_NE(key, 0U);
  EXPECT_EQ(SceneFingerprint(scene), key);
  // The last point of the last object (the hash's tail), a label, a relationship.
  SceneGraph last_point = scene;
  last_point.objects.back().points.xyz.back().z() += 0.001F;
  EXPECT_NE(ComputeSceneFingerprint(last_point), key);
  SceneGraph label = scene;
  label.objects[1].label += "s";
  EXPECT_NE(ComputeSceneFingerprint(label), key);
  SceneGraph related = scene;
  related.relationships.push_back({scene.objects[0].id, scene.objects[1].id, 3});
  const std::uint64_t related_key = ComputeSceneFingerprint(related);
  EXPECT_NE(related_key, key);
  related.relationships.back().predicate = 4;
  EXPECT_NE(ComputeSceneFingerprint(related), related_key);
  // A key set by the scene's owner is taken as is; computing ignores it.
  SceneGraph owned = scene;
  owned.content_key = 42;
  EXPECT_EQ(SceneFingerprint(owned), 42U);
  EXPECT_EQ(ComputeSceneFingerprint(owned), key);
}

TEST_F(AlignmentPipelineTest, FingerprintChangesWhenAPointMoves) {
  SceneGraph moved = pair_->source;
  const std::uint64_t before = SceneFingerprint(moved);
  moved.objects[0].points.xyz[0].x() += 0.001F;
  EXPECT_NE(SceneFingerprint(moved), before);
}

TEST_F(AlignmentPipelineTest, FingerprintChangesWhenAGraphOnlyObjectsCentroidOrBoxMoves) {
  SceneGraph graph = pair_->source;
  for (SceneObject& o : graph.objects) {
    o.centroid = ObjectPosition(o);
    o.points = {};
  }
  const std::uint64_t before = SceneFingerprint(graph);
  graph.objects[0].centroid->y() += 0.001F;
  const std::uint64_t moved = SceneFingerprint(graph);
  EXPECT_NE(moved, before);
  graph.objects[1].box = ObjectBox{};
  const std::uint64_t boxed = SceneFingerprint(graph);
  EXPECT_NE(boxed, moved);
  graph.objects[1].box->size.x() = 0.5F;
  EXPECT_NE(SceneFingerprint(graph), boxed);
}

TEST_F(AlignmentPipelineTest, FullCloudRegistrationRecoversTheGroundTruthTransform) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  RegisterOptions options;
  options.method = RegistrationMethod::kFullCloud;
  auto result = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_TRUE(result->success) << result->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(result->transform, pair_->gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(result->transform, pair_->gt), 5.0);
}

TEST_F(AlignmentPipelineTest, NodeMatchRegistrationReportsTheMatchesItUsed) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  RegisterOptions options;
  options.align.top_k = 1;
  options.full_cloud_fallback = false;  // the node matches' own result, whatever it is
  auto result = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_FALSE(result->matches_used.empty());
  EXPECT_NE(result->seed, RegistrationSeed::kFullCloud);
  if (!result->success) {
    EXPECT_FALSE(result->failure_reason.empty());
  }
}

TEST_F(AlignmentPipelineTest, WhenTheNodeMatchFitsAreRejectedTheWholeCloudsAreRegistered) {
  // The untrained model's node matches are noise. A fitness no fit from them reaches rejects
  // ICP from the pose and the fit on descriptors: the whole clouds give the transform, when asked
  // (the fallback is off by default).
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  RegisterOptions options;
  EXPECT_FALSE(options.full_cloud_fallback);
  options.full_cloud_fallback = true;
  options.align.top_k = 1;
  options.min_fitness = 0.95F;
  auto result = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_TRUE(result->success) << result->failure_reason;
  EXPECT_EQ(result->seed, RegistrationSeed::kFullCloud) << RegistrationSeedName(result->seed);
  EXPECT_TRUE(result->matches_used.empty());  // no node match gave this transform
  EXPECT_LT(RelativeRotationErrorDeg(result->transform, pair_->gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(result->transform, pair_->gt), 5.0);
  // Without the fallback the rejections are the answer, each stage's reason in order.
  RegisterOptions no_fallback = options;
  no_fallback.full_cloud_fallback = false;
  auto refused = (*pipeline)->Register(pair_->source, pair_->reference, no_fallback);
  ASSERT_TRUE(refused.ok());
  EXPECT_FALSE(refused->success);
  EXPECT_NE(refused->failure_reason.find("fitness"), std::string::npos) << refused->failure_reason;
  // Again, on the descriptors kept with each scene by the first call: the same answer.
  auto again = (*pipeline)->Register(pair_->source, pair_->reference, no_fallback);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->failure_reason, refused->failure_reason);
  EXPECT_EQ(again->correspondences, refused->correspondences);
  options.min_fitness = RegisterOptions{}.min_fitness;
  // A pair the overlap check rejects (here: a coverage nobody reaches) never gets the whole
  // clouds' transform: between scenes that do not overlap it would be a false placement.
  RegisterOptions rejected = options;
  rejected.align.min_coverage = 1.F;
  auto apart = (*pipeline)->Align(pair_->source, pair_->reference, rejected.align);
  ASSERT_TRUE(apart.ok()) << apart.status().ToString();
  ASSERT_FALSE(apart->overlapping);
  auto unplaced = (*pipeline)->Register(pair_->source, pair_->reference, rejected);
  ASSERT_TRUE(unplaced.ok()) << unplaced.status().ToString();
  EXPECT_NE(unplaced->seed, RegistrationSeed::kFullCloud);
  // The paper's path (no verification) falls back only when its fit is rejected.
  options.align.verify = false;
  auto plain = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  if (plain->seed == RegistrationSeed::kFullCloud) {
    options.full_cloud_fallback = false;
    auto alone = (*pipeline)->Register(pair_->source, pair_->reference, options);
    ASSERT_TRUE(alone.ok());
    EXPECT_FALSE(alone->success);
  }
}

TEST_F(AlignmentPipelineTest, BadRequestsAreRejectedWithTheRightCode) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  AlignOptions zero_k;
  zero_k.top_k = 0;
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, zero_k).status().code(),
            StatusCode::kInvalidArgument);
  AlignOptions variant;
  variant.model_variant = "no-such-model";
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, variant).status().code(),
            StatusCode::kInvalidArgument);
  AlignOptions modalities;
  modalities.modalities = "P,X";
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, modalities).status().code(),
            StatusCode::kInvalidArgument);
  SceneGraph lonely = pair_->source;
  lonely.objects.resize(1);
  lonely.relationships.clear();
  EXPECT_EQ((*pipeline)->Align(lonely, pair_->reference, {}).status().code(),
            StatusCode::kFailedPrecondition);
}

TEST_F(AlignmentPipelineTest, VocabularyThatDoesNotFitTheModelIsRefusedAtCreation) {
  auto other = AttributeVocabulary::FromTerms({{"color", "red"}});
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE(other->Save(*dir_ / "other.txt").ok());
  PipelineConfig config = Config();
  config.vocabulary_path = (*dir_ / "other.txt").string();
  EXPECT_EQ(CreateAlignmentPipeline(config).status().code(), StatusCode::kFailedPrecondition);
  config = Config();
  config.model_path = (*dir_ / "missing.safetensors").string();
  EXPECT_FALSE(CreateAlignmentPipeline(config).ok());
}

// A pair whose objects the attribute encoder alone tells apart: every object carries its own
// attribute word, the same in both scenes, so a true pair has cosine similarity 1 and the
// object centres decide nothing until verification uses them. Both sub-scenes are moved by
// their own random yaw + translation (SyntheticPairConfig), as the benchmark's "moved" setting.
class VerifiedAlignmentTest : public ::testing::Test {
 protected:
  static constexpr int kWords = 64;

  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-verified-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    std::vector<AttributeTerm> terms;
    for (int w = 0; w < kWords; ++w) terms.push_back({"color", "c" + std::to_string(w)});
    auto vocab = AttributeVocabulary::FromTerms(terms);
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 9;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());
    init.variant = model::kInvariantModelVariant;
    init.seed = 10;
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "inv.safetensors", init).ok());

    SyntheticRoomConfig room_config;
    room_config.furniture = 24;
    const SceneGraph room = MakeSyntheticRoom(room_config);
    SyntheticPairConfig pair_config;
    pair_config.seed = 4;
    pair_ = new SyntheticPair(MakeSyntheticPair(room, room_config.width, pair_config));
    for (SceneGraph* g : {&pair_->source, &pair_->reference}) {
      for (SceneObject& o : g->objects)
        o.attributes["color"] = {"c" + std::to_string(o.id % kWords)};
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete pair_;
  }

  static std::unique_ptr<AlignmentPipeline> Pipeline() {
    PipelineConfig c;
    c.model_path = (*dir_ / "model.safetensors").string();
    c.vocabulary_path = (*dir_ / "attributes.txt").string();
    auto p = CreateAlignmentPipeline(c);
    EXPECT_TRUE(p.ok()) << p.status().ToString();
    return p.ok() ? std::move(p).value() : nullptr;
  }

  static AlignOptions Options() {
    AlignOptions o;
    o.modalities = "A";
    return o;
  }

  static bool InBoth(std::int32_t id) {
    return pair_->source.FindObject(id) != nullptr && pair_->reference.FindObject(id) != nullptr;
  }

  static fs::path* dir_;
  static SyntheticPair* pair_;
};

fs::path* VerifiedAlignmentTest::dir_ = nullptr;
SyntheticPair* VerifiedAlignmentTest::pair_ = nullptr;

TEST_F(VerifiedAlignmentTest, MovedSceneGetsTheCoarseTransformAndOneToOneMatches) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  auto r = pipeline->Align(pair_->source, pair_->reference, Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->verification_attempted);
  ASSERT_TRUE(r->verified) << r->verification_failure;
  EXPECT_LT(RelativeRotationErrorDeg(r->coarse_transform, pair_->gt), 3.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->coarse_transform, pair_->gt), 20.0);
  EXPECT_GE(r->consistent_sources, 5);
  EXPECT_GT(r->coverage, 0.F);
  EXPECT_LE(r->coverage, 1.F);
  int consistent = 0;
  for (const AssignedMatch& a : r->assignment) consistent += a.consistent ? 1 : 0;
  EXPECT_EQ(r->overlapping, consistent >= 3 && r->coverage > Options().min_coverage);
  // One-to-one, every pair the true one; what has no counterpart stays unmatched.
  ASSERT_FALSE(r->assignment.empty());
  std::set<std::int32_t> refs;
  for (const AssignedMatch& a : r->assignment) {
    EXPECT_EQ(a.src_id, a.ref_id);
    EXPECT_TRUE(a.consistent);
    EXPECT_TRUE(refs.insert(a.ref_id).second) << "reference " << a.ref_id << " assigned twice";
  }
  EXPECT_GE(r->assignment.size(), 5U);
  // Assigned and unmatched sources partition the kept source objects, and an object the other
  // scene lacks is never assigned.
  EXPECT_EQ(r->assignment.size() + r->unmatched_source.size(), r->matches.size());
  for (const NodeMatch& m : r->matches) {
    if (InBoth(m.src_id)) continue;
    EXPECT_TRUE(
        std::binary_search(r->unmatched_source.begin(), r->unmatched_source.end(), m.src_id))
        << m.src_id;
  }
  // Candidates: the consistent counterpart first.
  for (const NodeMatch& m : r->matches) {
    if (!InBoth(m.src_id) || m.candidates.empty() || !m.candidates[0].consistent) continue;
    EXPECT_EQ(m.candidates[0].ref_id, m.src_id);
  }
  EXPECT_GE(r->verify_ms, 0.0);
  EXPECT_GE(r->match_ms, r->verify_ms);
}

TEST_F(VerifiedAlignmentTest, SixDofVerificationFindsTheSameMotion) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  AlignOptions o = Options();
  o.verification_model = VerificationModel::kRigid;
  auto r = pipeline->Align(pair_->source, pair_->reference, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->verified) << r->verification_failure;
  EXPECT_LT(RelativeRotationErrorDeg(r->coarse_transform, pair_->gt), 5.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->coarse_transform, pair_->gt), 30.0);
  for (const AssignedMatch& a : r->assignment) EXPECT_EQ(a.src_id, a.ref_id);
}

TEST_F(VerifiedAlignmentTest, VerificationOffKeepsThePapersRankingAndDecision) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  AlignOptions o = Options();
  o.verify = false;
  auto r = pipeline->Align(pair_->source, pair_->reference, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->verification_attempted);
  EXPECT_FALSE(r->verified);
  EXPECT_TRUE(r->coarse_transform.isIdentity());
  EXPECT_EQ(r->overlapping, r->alignment_score > o.overlap_threshold);
  EXPECT_EQ(r->overlapping, r->overlapping_by_score);
  for (const AssignedMatch& a : r->assignment) EXPECT_FALSE(a.consistent);
}

TEST_F(VerifiedAlignmentTest, TopKAssignmentIsBestPerSource) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  AlignOptions o = Options();
  o.assignment = AssignmentKind::kTopK;
  auto r = pipeline->Align(pair_->source, pair_->reference, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->verified);
  for (const AssignedMatch& a : r->assignment) {
    const auto m = std::find_if(r->matches.begin(), r->matches.end(),
                                [&](const NodeMatch& n) { return n.src_id == a.src_id; });
    ASSERT_NE(m, r->matches.end());
    EXPECT_EQ(m->candidates[0].ref_id, a.ref_id);
  }
}

TEST_F(VerifiedAlignmentTest, NonOverlappingScenesAreNotVerifiedOverlapping) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  // The reference with every id shifted: no attribute word in common with the source.
  SceneGraph other = pair_->reference;
  for (SceneObject& o : other.objects)
    o.attributes["color"] = {"c" + std::to_string((o.id + 31) % kWords)};
  AlignOptions o = Options();
  o.min_similarity = 0.9F;
  auto r = pipeline->Align(pair_->source, other, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->overlapping);
  EXPECT_TRUE(r->assignment.empty());
}

TEST_F(VerifiedAlignmentTest, RegistrationUsesTheConsistentPairsAndSaysWhereItsTransformCameFrom) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  RegisterOptions o;
  o.align = Options();
  auto r = pipeline->Register(pair_->source, pair_->reference, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->verified);
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, pair_->gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, pair_->gt), 5.0);
  EXPECT_LT(RelativeRotationErrorDeg(r->coarse_transform, pair_->gt), 3.0);
  for (const NodeMatch& m : r->matches_used) {
    ASSERT_EQ(m.candidates.size(), 1U);
    EXPECT_EQ(m.candidates[0].ref_id, m.src_id);
    EXPECT_TRUE(m.candidates[0].consistent);
  }
  EXPECT_EQ(r->seed, RegistrationSeed::kPoseIcp);
  // A fitness nobody reaches rejects ICP from the pose and the fit on descriptors: the whole
  // clouds are next when asked (the pair overlaps), and the stage says so.
  o.min_fitness = 1.F;
  o.full_cloud_fallback = true;
  auto fallback = pipeline->Register(pair_->source, pair_->reference, o);
  ASSERT_TRUE(fallback.ok()) << fallback.status().ToString();
  EXPECT_EQ(fallback->seed, RegistrationSeed::kFullCloud);
  EXPECT_TRUE(fallback->verified);
  o.min_fitness = 1.5F;
  EXPECT_EQ(pipeline->Register(pair_->source, pair_->reference, o).status().code(),
            StatusCode::kInvalidArgument);
}

// The final fit's settings: each out of its range is refused before any work, naming the field;
// the shipped ones and a changed valid one register the pair.
TEST_F(VerifiedAlignmentTest, BadFinalFitSettingsAreInvalidArgument) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  RegisterOptions base;
  base.align = Options();
  const std::vector<std::pair<std::string, std::function<void(RegisterOptions&)>>> bad = {
      {"fit_icp", [](RegisterOptions& o) { o.fit_icp.distances.clear(); }},
      {"fit_icp",
       [](RegisterOptions& o) {
         o.fit_icp.distances = {0.06F, 0.15F};
       }},
      {"fit_icp", [](RegisterOptions& o) { o.fit_icp.distances = {3.F}; }},
      {"fit_icp",
       [](RegisterOptions& o) {
         o.fit_icp.distances = {0.1F, 0.F};
       }},
      {"fit_icp", [](RegisterOptions& o) { o.fit_icp.iterations = 0; }},
      {"fit_icp", [](RegisterOptions& o) { o.fit_icp.max_tilt = -0.1F; }},
      {"fit_source_samples", [](RegisterOptions& o) { o.fit_source_samples = 0; }},
      {"fit_reference_samples", [](RegisterOptions& o) { o.fit_reference_samples = 1'000'000; }},
  };
  for (const auto& [field, spoil] : bad) {
    RegisterOptions o = base;
    spoil(o);
    const auto r = pipeline->Register(pair_->source, pair_->reference, o);
    ASSERT_EQ(r.status().code(), StatusCode::kInvalidArgument) << field;
    EXPECT_NE(r.status().message().find(field), std::string::npos) << r.status().ToString();
  }
  for (const std::size_t samples : {base.fit_source_samples, std::size_t{64}}) {
    RegisterOptions o = base;
    o.fit_source_samples = samples;
    const auto r = pipeline->Register(pair_->source, pair_->reference, o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_TRUE(r->success) << samples << ": " << r->failure_reason;
    EXPECT_EQ(r->seed, RegistrationSeed::kPoseIcp);
  }
}

TEST_F(VerifiedAlignmentTest, BadVerificationOptionsAreInvalidArgument) {
  auto pipeline = Pipeline();
  ASSERT_NE(pipeline, nullptr);
  AlignOptions o = Options();
  o.verify_candidates = 0;
  EXPECT_EQ(pipeline->Align(pair_->source, pair_->reference, o).status().code(),
            StatusCode::kInvalidArgument);
  o = Options();
  o.min_similarity = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(pipeline->Align(pair_->source, pair_->reference, o).status().code(),
            StatusCode::kInvalidArgument);
  o = Options();
  o.assignment = static_cast<AssignmentKind>(7);
  EXPECT_EQ(pipeline->Align(pair_->source, pair_->reference, o).status().code(),
            StatusCode::kInvalidArgument);
}

// The service's default pair: the pose search of the pose-invariant model's verified pairs uses
// the world-frame one's similarities under each pose. The attribute words make both models'
// matches right, so what the test sees is the geometry: the searched transform comes from the
// matched objects' points, far closer to the truth than the first pass's centre fit.
TEST_F(VerifiedAlignmentTest, PoseSearchRefinesTheTransformOnThePointsAndKeepsTrueMatches) {
  PipelineConfig c;
  c.model_path = (*dir_ / "inv.safetensors").string();
  c.vocabulary_path = (*dir_ / "attributes.txt").string();
  c.refinement_model_path = (*dir_ / "model.safetensors").string();
  auto pipeline = CreateAlignmentPipeline(c);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  AlignOptions off = Options();
  off.refine = false;
  auto first = (*pipeline)->Align(pair_->source, pair_->reference, off);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(first->verified) << first->verification_failure;
  EXPECT_FALSE(first->refined);

  auto r = (*pipeline)->Align(pair_->source, pair_->reference, Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->refined);
  EXPECT_TRUE(r->verified);
  EXPECT_GT(r->refine_ms, 0.0);
  EXPECT_GE(r->match_ms, r->refine_ms);
  EXPECT_FLOAT_EQ(r->min_similarity, kDefaultMinSimilarity);  // the world-frame model's floor
  EXPECT_EQ(r->overlapping, first->overlapping);              // the first pass decides
  EXPECT_FLOAT_EQ(r->coverage, first->coverage);
  EXPECT_EQ(r->consistent_assigned, first->consistent_assigned);
  EXPECT_LT(RelativeRotationErrorDeg(r->coarse_transform, pair_->gt), 0.5);
  EXPECT_LT(RelativeTranslationErrorCm(r->coarse_transform, pair_->gt), 3.0);
  EXPECT_LT(RelativeRotationErrorDeg(r->coarse_transform, pair_->gt),
            RelativeRotationErrorDeg(first->coarse_transform, pair_->gt) + 1e-3);
  ASSERT_GE(r->assignment.size(), 5U);
  for (const AssignedMatch& a : r->assignment) {
    EXPECT_EQ(a.src_id, a.ref_id);
    EXPECT_TRUE(a.consistent);
  }
  EXPECT_EQ(r->assignment.size() + r->unmatched_source.size(), r->matches.size());
  // The trace: the first pass as it was, and the hypotheses the search tried.
  EXPECT_TRUE(r->trace.first_pass_verified);
  EXPECT_TRUE(r->trace.first_pass_transform.isApprox(first->coarse_transform));
  ASSERT_FALSE(r->trace.hypotheses.empty());
  for (const auto& h : r->trace.hypotheses) {  // the centre fit and its yaw grid, screened
    EXPECT_TRUE(h.origin == "centre_fit" || h.origin == "turned" || h.origin == "alternative")
        << h.origin;
  }
  ASSERT_GE(r->trace.chosen, 0);
  EXPECT_TRUE(r->trace.hypotheses[static_cast<std::size_t>(r->trace.chosen)].transform.isApprox(
      r->coarse_transform));
  // Told that the scenes share a frame (they do not: the pair is moved), the identity is tried
  // first; its pairs' points do not lie on each other, so the search runs, with the identity as
  // one more hypothesis, and finds the right pose.
  AlignOptions shared = Options();
  shared.shared_frame = true;
  auto told = (*pipeline)->Align(pair_->source, pair_->reference, shared);
  ASSERT_TRUE(told.ok()) << told.status().ToString();
  ASSERT_GE(told->trace.hypotheses.size(), 2U);
  EXPECT_EQ(told->trace.hypotheses[0].origin, "shared_frame");
  ASSERT_GE(told->trace.chosen, 0);
  EXPECT_NE(told->trace.hypotheses[static_cast<std::size_t>(told->trace.chosen)].origin,
            "shared_frame");
  EXPECT_LT(RelativeRotationErrorDeg(told->coarse_transform, pair_->gt), 0.5);

  // A world-frame main model, or an invariant refinement model, is a configuration error.
  PipelineConfig wrong = c;
  std::swap(wrong.model_path, wrong.refinement_model_path);
  EXPECT_EQ(CreateAlignmentPipeline(wrong).status().code(), StatusCode::kInvalidArgument);
  wrong = c;
  wrong.refinement_model_path = c.model_path;
  EXPECT_EQ(CreateAlignmentPipeline(wrong).status().code(), StatusCode::kInvalidArgument);
  // So is a pose-search setting out of range, refused before any model is read.
  wrong = c;
  wrong.pose_search.max_tilt = -0.01F;
  EXPECT_EQ(CreateAlignmentPipeline(wrong).status().code(), StatusCode::kInvalidArgument);
  wrong = c;
  wrong.pose_search.yaw_steps = 0;
  EXPECT_EQ(CreateAlignmentPipeline(wrong).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
