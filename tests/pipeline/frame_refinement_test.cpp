#include "sgalign/pipeline/frame_refinement.h"

#include <algorithm>
#include <array>
#include <limits>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/model/random_init.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/scene_features_builder.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

class FrameRefinementTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto vocab = AttributeVocabulary::FromTerms({{"color", "white"}});
    ASSERT_TRUE(vocab.ok());
    vocab_ = new AttributeVocabulary(std::move(vocab).value());
    SyntheticRoomConfig room_config;
    room_config.furniture = 16;
    const SceneGraph room = MakeSyntheticRoom(room_config);
    SyntheticPairConfig pair_config;
    pair_config.seed = 7;
    pair_ = new SyntheticPair(MakeSyntheticPair(room, room_config.width, pair_config));
  }
  static void TearDownTestSuite() {
    delete vocab_;
    delete pair_;
  }

  static SceneFeatures World(const SceneGraph& graph) {
    FeatureOptions options;
    options.num_points = 256;
    auto f = BuildSceneFeatures(graph, *vocab_, options);
    EXPECT_TRUE(f.ok()) << f.status().ToString();
    return f.ok() ? std::move(f).value() : SceneFeatures{};
  }

  // A verified first pass whose assignment holds every object both scenes keep (rows by id),
  // all consistent, with the given transform.
  static VerifiedMatching FirstPass(const SceneFeatures& src, const SceneFeatures& ref,
                                    const Eigen::Matrix4f& transform, std::size_t max_pairs) {
    VerifiedMatching v;
    v.verified = true;
    v.transform = transform;
    for (int i = 0; i < src.num_objects() && v.assignment.size() < max_pairs; ++i) {
      for (int j = 0; j < ref.num_objects(); ++j) {
        if (src.object_ids[static_cast<std::size_t>(i)] !=
            ref.object_ids[static_cast<std::size_t>(j)])
          continue;
        v.assignment.push_back({i, j, 1.F});
        v.assignment_consistent.push_back(1);
      }
    }
    return v;
  }

  // Invariant similarities that single out the true pairs (same id): 0.8 against 0.1.
  static RowMatrixXf TruePairSimilarities(const SceneFeatures& src, const SceneFeatures& ref) {
    RowMatrixXf sim = RowMatrixXf::Constant(src.num_objects(), ref.num_objects(), 0.1F);
    for (int i = 0; i < src.num_objects(); ++i) {
      for (int j = 0; j < ref.num_objects(); ++j) {
        if (src.object_ids[static_cast<std::size_t>(i)] ==
            ref.object_ids[static_cast<std::size_t>(j)]) {
          sim(i, j) = 0.8F;
        }
      }
    }
    return sim;
  }

  // The matching the invariant similarities give under a known transform.
  static StatusOr<VerifiedMatching> AssignedUnder(const RowMatrixXf& sim, const SceneFeatures& src,
                                                  const SceneFeatures& ref,
                                                  const Eigen::Matrix4f& transform) {
    MatchVerificationConfig verification;
    verification.known_transform = transform;
    return VerifyAndAssign(sim, src.object_centres, ref.object_centres, verification,
                           ObjectRadii(src), ObjectRadii(ref));
  }

  // The reference's pose turned by 180 degrees about the room's middle, after `transform`.
  static Eigen::Matrix4f TurnedAboutTheMiddle(const SceneFeatures& ref,
                                              const Eigen::Matrix4f& transform) {
    const Eigen::Vector3f middle = ref.object_centres.colwise().mean().transpose();
    const Eigen::Matrix4f turn = YawTranslationTransform(
        static_cast<float>(M_PI),
        middle - Eigen::AngleAxisf(static_cast<float>(M_PI), Eigen::Vector3f::UnitZ()) * middle);
    return turn * transform;
  }

  // The refinement with every modality and the default verification.
  static StatusOr<RefinedMatching> Refine(const model::SgalignerModel& model,
                                          const SceneFeatures& src, const SceneFeatures& ref,
                                          const RowMatrixXf& invariant,
                                          const VerifiedMatching& first,
                                          const FrameRefinementConfig& config) {
    model::EmbeddingWorkspace workspace;
    return RefineInSharedFrame(model, src, ref, invariant, first, model::Modalities::All(), {},
                               config, &workspace);
  }

  // A random-init world-frame model for the fixture's vocabulary and 256 points per object.
  static auto RandomFrameModel() {
    model::RandomInitOptions init;
    init.vocab_size = vocab_->size();
    init.num_points = 256;
    return model::SgalignerModel::FromWeights(model::RandomInitWeights(init));
  }

  static AttributeVocabulary* vocab_;
  static SyntheticPair* pair_;
};

AttributeVocabulary* FrameRefinementTest::vocab_ = nullptr;
SyntheticPair* FrameRefinementTest::pair_ = nullptr;

TEST_F(FrameRefinementTest, MovedFeaturesAreTheOriginalSamplesMovedAndTurned) {
  const Eigen::Matrix4f m = YawTranslationTransform(2.3F, {4.F, -7.F, 0.5F});
  const Eigen::Matrix3f r = m.topLeftCorner<3, 3>();
  const Eigen::Vector3f t = m.topRightCorner<3, 1>();
  const SceneFeatures original = World(pair_->source);
  auto moved = TransformedWorldFeatures(original, m);
  ASSERT_TRUE(moved.ok()) << moved.status().ToString();
  ASSERT_EQ(moved->object_ids, original.object_ids);
  ASSERT_EQ(moved->points.rows(), original.points.rows());
  for (Eigen::Index i = 0; i < original.points.rows(); ++i) {
    const Eigen::Vector3f expected = r * original.points.row(i).transpose() + t;
    ASSERT_LT((moved->points.row(i).transpose() - expected).norm(), 1e-4F) << i;
  }
  for (Eigen::Index i = 0; i < original.structure.rows(); ++i) {
    EXPECT_LT(
        (moved->structure.row(i).transpose() - r * original.structure.row(i).transpose()).norm(),
        1e-4F);
    EXPECT_LT((moved->object_centres.row(i).transpose() -
               (r * original.object_centres.row(i).transpose() + t))
                  .norm(),
              1e-4F);
  }
  EXPECT_LT((moved->centre - (r * original.centre + t)).norm(), 1e-4F);
  EXPECT_EQ(moved->edges, original.edges);
  EXPECT_EQ(moved->attributes, original.attributes);
  // What pre-processing the moved scene gives keeps the same objects; its samples are another
  // farthest-point sample of each (the start is seeded by the points themselves).
  const SceneFeatures direct = World(TransformedSceneGraph(pair_->source, m));
  EXPECT_EQ(direct.object_ids, moved->object_ids);
  EXPECT_LT((direct.object_centres - moved->object_centres).cwiseAbs().maxCoeff(), 1e-3F);
}

TEST_F(FrameRefinementTest, InvariantFeaturesDoNotMove) {
  SceneFeatures f = World(pair_->source);
  f.frame = FeatureFrame::kInvariant;
  EXPECT_EQ(TransformedWorldFeatures(f, Eigen::Matrix4f::Identity()).status().code(),
            StatusCode::kInvalidArgument);
}

TEST_F(FrameRefinementTest, PolishingRecoversTheMotionFromTheMatchedObjectsEvenWhenTurnedAway) {
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  FrameRefinementConfig config;
  // The first pass's transform near the truth, and one turned by 180 degrees about the
  // reference's centre (what a few large objects allow the centre fit).
  const Eigen::Matrix4f near = YawTranslationTransform(0.03F, {0.15F, -0.1F, 0.F}) * pair_->gt;
  const Eigen::Matrix4f turned = YawTranslationTransform(3.14159F, {0.F, 0.F, 0.F});
  const Eigen::Vector3f c = ref.centre;
  const Eigen::Matrix4f about_centre =
      YawTranslationTransform(0.F, c) * turned * YawTranslationTransform(0.F, -c) * pair_->gt;
  for (const Eigen::Matrix4f& start : {near, about_centre}) {
    const VerifiedMatching first = FirstPass(src, ref, start, 100);
    ASSERT_GE(first.assignment.size(), 5U);
    const Eigen::Matrix4f polished = PolishedTransform(src, ref, first, config);
    EXPECT_LT(RelativeRotationErrorDeg(polished, pair_->gt), 0.3);
    EXPECT_LT(RelativeTranslationErrorCm(polished, pair_->gt), 2.0);
  }
  // Fewer than 3 matched objects: the first pass's transform as it is.
  const VerifiedMatching two = FirstPass(src, ref, near, 2);
  EXPECT_TRUE(PolishedTransform(src, ref, two, config).isApprox(near));
}

TEST_F(FrameRefinementTest, RefusesAnUnverifiedFirstPassAndRowsThatDisagree) {
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  model::EmbeddingWorkspace workspace;
  const RowMatrixXf sim = RowMatrixXf::Zero(src.num_objects(), ref.num_objects());
  VerifiedMatching unverified = FirstPass(src, ref, pair_->gt, 100);
  unverified.verified = false;
  EXPECT_EQ(RefineInSharedFrame(**model, src, ref, sim, unverified, model::Modalities::All(), {},
                                {}, &workspace)
                .status()
                .code(),
            StatusCode::kFailedPrecondition);
  const RowMatrixXf wrong = RowMatrixXf::Zero(src.num_objects() + 1, ref.num_objects());
  EXPECT_EQ(RefineInSharedFrame(**model, src, ref, wrong, FirstPass(src, ref, pair_->gt, 100),
                                model::Modalities::All(), {}, {}, &workspace)
                .status()
                .code(),
            StatusCode::kFailedPrecondition);
  FrameRefinementConfig bad;
  bad.frame_weight = 1.5F;
  EXPECT_EQ(RefineInSharedFrame(**model, src, ref, sim, FirstPass(src, ref, pair_->gt, 100),
                                model::Modalities::All(), {}, bad, &workspace)
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  FrameRefinementConfig negative_tilt;
  negative_tilt.max_tilt = -0.1F;
  EXPECT_EQ(RefineInSharedFrame(**model, src, ref, sim, FirstPass(src, ref, pair_->gt, 100),
                                model::Modalities::All(), {}, negative_tilt, &workspace)
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

TEST_F(FrameRefinementTest, RefusesBadRoundsAlternativesTurnsAndSupports) {
  for (const auto& change : std::vector<void (*)(FrameRefinementConfig&)>{
           [](FrameRefinementConfig& c) { c.rounds = 0; },
           [](FrameRefinementConfig& c) { c.alternatives = -1; },
           [](FrameRefinementConfig& c) { c.alternative_support = -0.5F; },
           [](FrameRefinementConfig& c) { c.turns = -1; },
           [](FrameRefinementConfig& c) { c.turn_support = -0.5F; },
           [](FrameRefinementConfig& c) { c.input_frame_support = -0.5F; },
       }) {
    FrameRefinementConfig config;
    change(config);
    EXPECT_EQ(ValidateFrameRefinementConfig(config).code(), StatusCode::kInvalidArgument);
  }
  EXPECT_TRUE(ValidateFrameRefinementConfig(FrameRefinementConfig{}).ok());
}

TEST_F(FrameRefinementTest, AnotherPoseTheCandidatesSupportReplacesAWrongFirstPass) {
  // The first pass verified the reference's pose turned by 180 degrees about the room's middle;
  // the invariant similarities single out the true pairs (0.8 against 0.1), of which only a few
  // large objects stay consistent under that pose. Only the other pose's refinement (the fit
  // without the candidates the wrong pose explains) finds the truth.
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  const RowMatrixXf invariant = TruePairSimilarities(src, ref);
  ASSERT_GE((invariant.array() > 0.5F).count(), 8);
  auto first = AssignedUnder(invariant, src, ref, TurnedAboutTheMiddle(ref, pair_->gt));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  first->consistent_sources = std::max(first->consistent_sources, 3);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  FrameRefinementConfig config;
  config.alternatives = 1;
  config.alternative_support = 0.F;
  auto refined = Refine(**model, src, ref, invariant, *first, config);
  ASSERT_TRUE(refined.ok()) << refined.status().ToString();
  ASSERT_TRUE(refined->matching.verified);
  EXPECT_LT(RelativeRotationErrorDeg(refined->matching.transform, pair_->gt), 2.0);
  config.alternatives = 0;
  auto kept = Refine(**model, src, ref, invariant, *first, config);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  // Without the alternative the wrong pose stands (else this test would show nothing).
  ASSERT_TRUE(kept->matching.verified);
  EXPECT_GT(RelativeRotationErrorDeg(kept->matching.transform, pair_->gt), 20.0);

  // The result turned by 180 degrees about its matched centres, which the invariant
  // similarities agree with far more, replaces it (from a start farther off than the other
  // pose's, as the matched centres' mean is not the room's middle).
  config.turns = 1;
  config.turn_support = 0.F;
  auto turned = Refine(**model, src, ref, invariant, *first, config);
  ASSERT_TRUE(turned.ok()) << turned.status().ToString();
  ASSERT_TRUE(turned->matching.verified);
  EXPECT_LT(RelativeRotationErrorDeg(turned->matching.transform, pair_->gt), 5.0);
}

TEST_F(FrameRefinementTest, TheInputFrameReplacesAWrongPoseOnlyWhereTheScansShareAFrame) {
  // The source put into the reference's frame: the truth is the identity. The first pass kept
  // the pose turned by 180 degrees about the room's middle, and no other pose is tried.
  const SceneFeatures shared = World(TransformedSceneGraph(pair_->source, pair_->gt));
  const SceneFeatures ref = World(pair_->reference);
  const RowMatrixXf invariant = TruePairSimilarities(shared, ref);
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  auto first = AssignedUnder(invariant, shared, ref, TurnedAboutTheMiddle(ref, identity));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  first->consistent_sources = std::max(first->consistent_sources, 3);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  FrameRefinementConfig config;
  config.alternatives = 0;
  config.input_frame = false;
  auto kept = Refine(**model, shared, ref, invariant, *first, config);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  ASSERT_TRUE(kept->matching.verified);
  ASSERT_GT(RelativeRotationErrorDeg(kept->matching.transform, identity), 20.0);
  // The input frame lays the true pairs onto each other: taken as given, not polished.
  config.input_frame = true;
  auto given = Refine(**model, shared, ref, invariant, *first, config);
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  ASSERT_TRUE(given->matching.verified);
  EXPECT_TRUE(given->matching.transform.isApprox(identity));
  EXPECT_GE(ConsistentAssigned(given->matching), 8);

  // The scans in their own frames: the input frame lays nothing onto anything, and the result
  // is the one without it.
  const SceneFeatures src = World(pair_->source);
  ASSERT_GT(RelativeRotationErrorDeg(pair_->gt, identity), 20.0);
  const RowMatrixXf moved_invariant = TruePairSimilarities(src, ref);
  const Eigen::Matrix4f near = YawTranslationTransform(0.03F, {0.15F, -0.1F, 0.F}) * pair_->gt;
  auto near_first = AssignedUnder(moved_invariant, src, ref, near);
  ASSERT_TRUE(near_first.ok()) << near_first.status().ToString();
  near_first->consistent_sources = std::max(near_first->consistent_sources, 3);
  auto with = Refine(**model, src, ref, moved_invariant, *near_first, config);
  config.input_frame = false;
  auto without = Refine(**model, src, ref, moved_invariant, *near_first, config);
  ASSERT_TRUE(with.ok() && without.ok());
  ASSERT_TRUE(with->matching.verified);
  EXPECT_TRUE(with->matching.transform.isApprox(without->matching.transform));
  EXPECT_LT(RelativeRotationErrorDeg(with->matching.transform, pair_->gt), 0.5);
}

TEST_F(FrameRefinementTest, TheInputFrameStandsWhereTheFrameModelAssignsNoPair) {
  // As above, the source in the reference's frame and a first pass turned by 180 degrees. The
  // assignment's threshold is the world-frame model's largest cosine in that frame, so it
  // assigns no pair there, while the invariant similarities of the true pairs stay above it.
  const SceneFeatures shared = World(TransformedSceneGraph(pair_->source, pair_->gt));
  const SceneFeatures ref = World(pair_->reference);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  model::EmbeddingWorkspace workspace;
  model::SceneEmbeddings src_emb;
  model::SceneEmbeddings ref_emb;
  ASSERT_TRUE(
      (*model)->Embed(shared, shared.centre, model::Modalities::All(), &workspace, &src_emb).ok());
  ASSERT_TRUE(
      (*model)->Embed(ref, shared.centre, model::Modalities::All(), &workspace, &ref_emb).ok());
  const float highest = ComputePairSimilarity(src_emb.joint, ref_emb.joint).src_ref.maxCoeff();
  ASSERT_LT(highest, 0.999F);
  RowMatrixXf invariant = TruePairSimilarities(shared, ref);
  invariant = (invariant.array() > 0.5F)
                  .select(RowMatrixXf::Ones(invariant.rows(), invariant.cols()), invariant);
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  auto first = AssignedUnder(invariant, shared, ref, TurnedAboutTheMiddle(ref, identity));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  first->consistent_sources = std::max(first->consistent_sources, 3);
  FrameRefinementConfig config;
  config.alternatives = 0;
  MatchVerificationConfig verification;
  verification.min_similarity = highest;
  auto given = RefineInSharedFrame(**model, shared, ref, invariant, *first,
                                   model::Modalities::All(), verification, config, &workspace);
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  // No pair assigned, yet the input frame stands: its sources' candidates are consistent with
  // it, as the centre fit counts them.
  ASSERT_TRUE(given->matching.assignment.empty());
  ASSERT_TRUE(given->matching.verified) << given->matching.failure_reason;
  EXPECT_TRUE(given->matching.transform.isApprox(identity));
  EXPECT_GE(given->matching.consistent_sources, 8);
}

TEST_F(FrameRefinementTest, ThePointsRankTheTrueCounterpartAboveANearbyLookAlike) {
  // The source in the reference's frame (the truth is the identity) and the refined similarity
  // the invariant one alone (frame weight 0), so the ranking's bonus is all that differs. One
  // source object's look-alike: a reference object whose centre lies well inside the
  // consistency radius but none of whose points lies near the source object's.
  const SceneFeatures shared = World(TransformedSceneGraph(pair_->source, pair_->gt));
  const SceneFeatures ref = World(pair_->reference);
  RowMatrixXf invariant = TruePairSimilarities(shared, ref);
  const std::vector<float> src_radii = ObjectRadii(shared);
  const std::vector<float> ref_radii = ObjectRadii(ref);
  const MatchVerificationConfig verification;
  const auto row_of = [&](int id) {
    const auto it = std::find(ref.object_ids.begin(), ref.object_ids.end(), id);
    return it == ref.object_ids.end() ? -1 : static_cast<int>(it - ref.object_ids.begin());
  };
  const auto nearest_sq = [&](const Eigen::Vector3f& x, int j) {
    float best = std::numeric_limits<float>::max();
    for (int k = 0; k < ref.num_points; ++k) {
      const Eigen::Vector3f q = ref.points.row(static_cast<Eigen::Index>(j) * ref.num_points + k);
      best = std::min(best, (q - x).squaredNorm());
    }
    return best;
  };
  int src_row = -1;
  int true_row = -1;
  int look_alike = -1;
  // The share of the source object's samples (every 8th: the refinement's 32 of 256) within
  // `distance` of reference object j's points.
  const auto share_within = [&](int i, int j, float distance) {
    int in = 0;
    int all = 0;
    for (int k = 0; k < shared.num_points; k += 8, ++all) {
      const Eigen::Vector3f x =
          shared.points.row(static_cast<Eigen::Index>(i) * shared.num_points + k);
      in += nearest_sq(x, j) < distance * distance ? 1 : 0;
    }
    return static_cast<float>(in) / static_cast<float>(all);
  };
  for (int i = 0; i < shared.num_objects() && look_alike < 0; ++i) {
    const int t = row_of(shared.object_ids[static_cast<std::size_t>(i)]);
    // A counterpart the source object lies on for the most part (not a wall seen in part).
    if (t < 0 || share_within(i, t, 0.12F) < 0.6F) continue;
    for (int j = 0; j < ref.num_objects() && look_alike < 0; ++j) {
      if (j == t) continue;
      const float tau = verification.consistency_threshold +
                        verification.size_factor * std::max(src_radii[static_cast<std::size_t>(i)],
                                                            ref_radii[static_cast<std::size_t>(j)]);
      const float r = (shared.object_centres.row(i) - ref.object_centres.row(j)).norm();
      if (r < 0.5F * tau && share_within(i, j, 0.3F) == 0.F) {
        src_row = i;
        true_row = t;
        look_alike = j;
      }
    }
  }
  ASSERT_GE(look_alike, 0) << "no look-alike inside the consistency radius in the fixture";
  // The look-alike a little more similar than the true counterpart: under the centre test's
  // bonus (at least 0.75 inside half the radius) it stays first.
  invariant(src_row, look_alike) = invariant(src_row, true_row) + 0.03F;
  auto first = AssignedUnder(invariant, shared, ref, Eigen::Matrix4f::Identity());
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  first->consistent_sources = std::max(first->consistent_sources, 3);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  FrameRefinementConfig config;
  config.frame_weight = 0.F;
  config.alternatives = 0;
  const auto first_ranked = [&](const FrameRefinementConfig& c) {
    auto refined = Refine(**model, shared, ref, invariant, *first, c);
    EXPECT_TRUE(refined.ok()) << refined.status().ToString();
    EXPECT_TRUE(refined.ok() && refined->matching.verified);
    if (!refined.ok() || !refined->matching.verified) return -1;
    const RankedCandidate& top = refined->matching.ranking[static_cast<std::size_t>(src_row)][0];
    if (top.ref_row == true_row) {
      EXPECT_GT(top.agreement, 0.5F);
    }
    return top.ref_row;
  };
  config.point_ranking = false;
  ASSERT_EQ(first_ranked(config), look_alike);
  config.point_ranking = true;
  EXPECT_EQ(first_ranked(config), true_row);
}

// A rectangular room's shell (a floor 6 m x 4 m and four walls), which the turn by 180 degrees
// about its middle (3, 2) lays onto itself, and three L-shaped objects that it does not.
SceneGraph ShellAndThreeObjects() {
  SyntheticRng rng(11);
  SceneGraph g;
  g.scene_id = "shell";
  const auto add = [&g](const char* label, std::vector<Eigen::Vector3f> points) {
    SceneObject o;
    o.id = static_cast<std::int32_t>(g.objects.size()) + 1;
    o.label = label;
    o.points.xyz = std::move(points);
    g.objects.push_back(std::move(o));
  };
  const float density = 200.F;
  const float noise = 0.005F;
  const Eigen::Vector3f up(0.F, 0.F, 2.5F);
  add("floor",
      SamplePlanarPatch({0.F, 0.F, 0.F}, {6.F, 0.F, 0.F}, {0.F, 4.F, 0.F}, density, noise, rng));
  add("wall", SamplePlanarPatch({0.F, 0.F, 0.F}, {6.F, 0.F, 0.F}, up, density, noise, rng));
  add("wall", SamplePlanarPatch({0.F, 4.F, 0.F}, {6.F, 0.F, 0.F}, up, density, noise, rng));
  add("wall", SamplePlanarPatch({0.F, 0.F, 0.F}, {0.F, 4.F, 0.F}, up, density, noise, rng));
  add("wall", SamplePlanarPatch({6.F, 0.F, 0.F}, {0.F, 4.F, 0.F}, up, density, noise, rng));
  const std::array<Eigen::Vector3f, 3> places = {Eigen::Vector3f(1.F, 1.F, 0.45F),
                                                 Eigen::Vector3f(4.5F, 1.2F, 0.45F),
                                                 Eigen::Vector3f(2.F, 3.F, 0.45F)};
  for (std::size_t k = 0; k < places.size(); ++k) {
    const Eigen::Matrix4f pose = YawTranslationTransform(0.7F * static_cast<float>(k), places[k]);
    std::vector<Eigen::Vector3f> points = SampleLShapedObject(density, noise, rng);
    for (Eigen::Vector3f& p : points) {
      p = pose.topLeftCorner<3, 3>() * p + pose.topRightCorner<3, 1>();
    }
    add("chair", std::move(points));
  }
  return g;
}

TEST_F(FrameRefinementTest, TheFrameModelTakesTheInputFrameWhereTheInvariantPairsFavourATurn) {
  // One scan in the same frame twice (the truth is the identity). The invariant similarities
  // favour the turned room: the floor and each wall with the wall the turn lays it onto are the
  // most alike (0.95), a wall with itself below the assignment's floor (0.2), the three objects
  // with themselves just above it (0.45). The first pass kept the turned pose. The invariant
  // pairs then lie on each other under the turn (floor and walls: 5 x 0.95) about twice as well
  // as in the input frame (floor and objects: 0.95 + 3 x 0.45), below the input frame's
  // support; the frame-aware model, which sees the objects as they lie, finds every pair alike
  // in the input frame and the objects apart under the turn.
  const SceneGraph scan = ShellAndThreeObjects();
  SceneGraph again = scan;
  again.scene_id = "shell again";
  const SceneFeatures src = World(again);
  const SceneFeatures ref = World(scan);
  ASSERT_EQ(src.num_objects(), 8);
  RowMatrixXf invariant = RowMatrixXf::Constant(8, 8, 0.1F);
  invariant(0, 0) = 0.95F;
  for (const auto& [a, b] : {std::pair(1, 2), std::pair(3, 4)}) {
    invariant(a, b) = invariant(b, a) = 0.95F;
    invariant(a, a) = invariant(b, b) = 0.2F;
  }
  for (int k = 5; k < 8; ++k) invariant(k, k) = 0.45F;
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  const Eigen::Matrix4f turned =
      YawTranslationTransform(static_cast<float>(M_PI), Eigen::Vector3f(6.F, 4.F, 0.F));
  auto first = AssignedUnder(invariant, src, ref, turned);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_EQ(ConsistentAssigned(*first), 5);
  first->consistent_sources = std::max(first->consistent_sources, 3);
  auto model = RandomFrameModel();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  FrameRefinementConfig config;
  config.alternatives = 0;
  config.input_frame_similarity_judge = false;
  auto kept = Refine(**model, src, ref, invariant, *first, config);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  ASSERT_TRUE(kept->matching.verified);
  // Without the judge the turned pose stands (else this test would show nothing).
  ASSERT_GT(RelativeRotationErrorDeg(kept->matching.transform, identity), 170.0);
  config.input_frame_similarity_judge = true;
  auto given = Refine(**model, src, ref, invariant, *first, config);
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  ASSERT_TRUE(given->matching.verified);
  EXPECT_TRUE(given->matching.transform.isApprox(identity));
  EXPECT_EQ(ConsistentAssigned(given->matching), 8);
}

TEST_F(FrameRefinementTest, PolishingTakesOutATiltOfGravityFarFromTheOrigin) {
  // The source scanned with gravity tilted by 2.5 degrees, 40 m from its frame's origin.
  Eigen::Matrix4f move = YawTranslationTransform(1.1F, {40.F, -25.F, 0.2F});
  move.topLeftCorner<3, 3>() =
      Eigen::AngleAxisf(0.0436F, Eigen::Vector3f(0.6F, 0.8F, 0.F)).toRotationMatrix() *
      move.topLeftCorner<3, 3>();
  const SceneFeatures src = World(TransformedSceneGraph(pair_->source, move));
  const SceneFeatures ref = World(pair_->reference);
  const Eigen::Matrix4f gt = pair_->gt * InverseRigidTransform(move);
  // The first pass fits yaw and translation only.
  const float yaw = std::atan2(gt(1, 0), gt(0, 0));
  const Eigen::Matrix4f start = YawTranslationTransform(yaw + 0.02F, gt.topRightCorner<3, 1>());
  const VerifiedMatching first = FirstPass(src, ref, start, 100);
  ASSERT_GE(first.assignment.size(), 5U);
  FrameRefinementConfig config;
  const Eigen::Matrix4f polished = PolishedTransform(src, ref, first, config);
  EXPECT_LT(RelativeRotationErrorDeg(polished, gt), 0.3);
  // The transform's translation mixes with its rotation 40 m out; the objects are what must land.
  for (Eigen::Index i = 0; i < src.object_centres.rows(); ++i) {
    const Eigen::Vector3f c = src.object_centres.row(i).transpose();
    EXPECT_LT((TransformPoint(polished, c) - TransformPoint(gt, c)).norm(), 0.02F) << i;
  }
  // About gravity only, the tilt stays.
  config.max_tilt = 0.F;
  EXPECT_GT(RelativeRotationErrorDeg(PolishedTransform(src, ref, first, config), gt), 2.0);
}

}  // namespace
}  // namespace sgalign
