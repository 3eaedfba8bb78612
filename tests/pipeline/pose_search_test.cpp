#include "sgalign/pipeline/pose_search.h"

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

class PoseSearchTest : public ::testing::Test {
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

  // The search with a fixed similarity (no frame-aware model), the default verification.
  static StatusOr<PoseSearchResult> Search(const SceneFeatures& src, const SceneFeatures& ref,
                                           const RowMatrixXf& sim, const VerifiedMatching& first,
                                           bool shared_frame, const PoseSearchConfig& config = {}) {
    const MatchVerificationConfig verification;
    const PoseSearchInput input{src, ref, sim, first, verification, shared_frame};
    const SimilarityUnderPose fixed = [&](const Eigen::Matrix4f&) -> StatusOr<RowMatrixXf> {
      return sim;
    };
    return SearchPose(input, fixed, config);
  }

  static AttributeVocabulary* vocab_;
  static SyntheticPair* pair_;
};

AttributeVocabulary* PoseSearchTest::vocab_ = nullptr;
SyntheticPair* PoseSearchTest::pair_ = nullptr;

TEST_F(PoseSearchTest, MovedFeaturesAreTheOriginalSamplesMovedAndTurned) {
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

TEST_F(PoseSearchTest, InvariantFeaturesDoNotMove) {
  SceneFeatures f = World(pair_->source);
  f.frame = FeatureFrame::kInvariant;
  EXPECT_EQ(TransformedWorldFeatures(f, Eigen::Matrix4f::Identity()).status().code(),
            StatusCode::kInvalidArgument);
}

TEST_F(PoseSearchTest, AlternationRecoversTheMotionFromACentreFitThatIsOffByDegrees) {
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  const RowMatrixXf sim = TruePairSimilarities(src, ref);
  const Eigen::Matrix4f near = YawTranslationTransform(0.05F, {0.15F, -0.1F, 0.F}) * pair_->gt;
  auto first = AssignedUnder(sim, src, ref, near);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  auto found = Search(src, ref, sim, *first, /*shared_frame=*/false);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_TRUE(found->found);
  // The answer comes from the centre fit or a start of its yaw grid (the screening ranks them
  // by score; a grid neighbour that ICP brings in may score as high).
  ASSERT_GE(found->chosen, 0);
  const PoseOrigin origin = found->hypotheses[static_cast<std::size_t>(found->chosen)].origin;
  EXPECT_TRUE(origin == PoseOrigin::kCentreFit || origin == PoseOrigin::kTurned);
  // From 2.9 degrees and 18 cm off to within ICP's accuracy on partial views.
  EXPECT_LT(RelativeRotationErrorDeg(found->matching.transform, pair_->gt), 0.5);
  EXPECT_LT(RelativeTranslationErrorCm(found->matching.transform, pair_->gt), 5.0);
  EXPECT_GE(found->hypotheses.front().rounds, 1);
  // Every assigned pair is a true one, and every object both scenes keep is assigned.
  int shared = 0;
  for (int i = 0; i < src.num_objects(); ++i) {
    for (int j = 0; j < ref.num_objects(); ++j) {
      shared += src.object_ids[static_cast<std::size_t>(i)] ==
                ref.object_ids[static_cast<std::size_t>(j)];
    }
  }
  EXPECT_EQ(static_cast<int>(found->matching.assignment.size()), shared);
  for (const AssignedPair& p : found->matching.assignment) {
    EXPECT_EQ(src.object_ids[static_cast<std::size_t>(p.src_row)],
              ref.object_ids[static_cast<std::size_t>(p.ref_row)]);
  }
  // The ranking's bonus comes from the points: a true counterpart agrees, and is first.
  for (const AssignedPair& p : found->matching.assignment) {
    const RankedCandidate& top = found->matching.ranking[static_cast<std::size_t>(p.src_row)][0];
    EXPECT_EQ(top.ref_row, p.ref_row);
    EXPECT_GT(top.agreement, 0.F);
  }
}

TEST_F(PoseSearchTest, ASharedFrameIsThePoseWhenToldAndAWrongCentreFitIsMendedWhenNot) {
  // The reference moved into the source's frame (the shared-frame setting): the identity is the
  // truth. The centre fit is 45 degrees and a metre off.
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref =
      World(TransformedSceneGraph(pair_->reference, InverseRigidTransform(pair_->gt)));
  const RowMatrixXf sim = TruePairSimilarities(src, ref);
  const Eigen::Matrix4f wrong =
      YawTranslationTransform(static_cast<float>(M_PI) / 4.F, {1.F, -0.5F, 0.F});
  RowMatrixXf look_alike = RowMatrixXf::Constant(sim.rows(), sim.cols(), 0.5F);
  auto first = AssignedUnder(look_alike, src, ref, wrong);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  PoseSearchConfig one;
  one.hypotheses = 1;
  auto with = Search(src, ref, sim, *first, /*shared_frame=*/true, one);
  ASSERT_TRUE(with.ok()) << with.status().ToString();
  ASSERT_TRUE(with->found);
  // The shared frame leaves enough consistent pairs: it is the answer, judged as given, and no
  // other start is tried.
  ASSERT_EQ(with->hypotheses.size(), 1U);
  EXPECT_EQ(with->hypotheses[0].origin, PoseOrigin::kSharedFrame);
  EXPECT_TRUE(with->hypotheses[0].feasible);
  EXPECT_EQ(with->hypotheses[0].rounds, 0);
  EXPECT_EQ(with->chosen, 0);
  EXPECT_TRUE(with->matching.transform.isIdentity());
  EXPECT_LT(RelativeRotationErrorDeg(with->matching.transform, Eigen::Matrix4f::Identity()), 0.3);
  EXPECT_LT(RelativeTranslationErrorCm(with->matching.transform, Eigen::Matrix4f::Identity()), 2.0);
  // Not told, the search has no such start, and a start of the yaw grid, with the translation
  // the candidates vote for, mends the fit as well.
  PoseSearchConfig all;
  all.hypotheses = 8;
  auto without = Search(src, ref, sim, *first, /*shared_frame=*/false, all);
  ASSERT_TRUE(without.ok()) << without.status().ToString();
  for (const PoseHypothesis& h : without->hypotheses) {
    EXPECT_NE(h.origin, PoseOrigin::kSharedFrame);
  }
  ASSERT_TRUE(without->found);
  EXPECT_EQ(without->hypotheses[static_cast<std::size_t>(without->chosen)].origin,
            PoseOrigin::kTurned);
  EXPECT_LT(RelativeRotationErrorDeg(without->matching.transform, Eigen::Matrix4f::Identity()),
            0.3);
  // A yaw grid of one step has no turned starts.
  PoseSearchConfig no_turns = all;
  no_turns.yaw_steps = 1;
  auto plain = Search(src, ref, sim, *first, /*shared_frame=*/false, no_turns);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  ASSERT_FALSE(plain->hypotheses.empty());
  for (const PoseHypothesis& h : plain->hypotheses) EXPECT_NE(h.origin, PoseOrigin::kTurned);
}

TEST_F(PoseSearchTest, RefusesBadSettingsAndSizesThatDisagreeAndSearchesFromAnUnverifiedFirstPass) {
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  const RowMatrixXf sim = TruePairSimilarities(src, ref);
  auto first = AssignedUnder(sim, src, ref, pair_->gt);
  ASSERT_TRUE(first.ok());
  const auto code = [&](const PoseSearchConfig& c) {
    return Search(src, ref, sim, *first, false, c).status().code();
  };
  std::vector<PoseSearchConfig> bad(8);
  bad[0].hypotheses = 0;
  bad[1].fine_distance = 0.F;
  bad[2].coarse_distance = 0.01F;  // below fine_distance
  bad[3].points_per_object = 2;
  bad[4].max_tilt = std::numeric_limits<float>::quiet_NaN();
  bad[5].yaw_steps = 0;
  bad[6].yaw_steps = 73;
  bad[7].screening_stride = 17;
  for (const PoseSearchConfig& c : bad) EXPECT_EQ(code(c), StatusCode::kInvalidArgument);
  EXPECT_EQ(code({}), StatusCode::kOk);
  // A first pass that did not verify: the search starts from the scenes' frames and its grid.
  VerifiedMatching unverified = *first;
  unverified.verified = false;
  auto from_grid = Search(src, ref, sim, unverified, false);
  ASSERT_TRUE(from_grid.ok()) << from_grid.status().ToString();
  ASSERT_TRUE(from_grid->found);
  EXPECT_LT(RelativeRotationErrorDeg(from_grid->matching.transform, pair_->gt), 0.5);
  EXPECT_LT(RelativeTranslationErrorCm(from_grid->matching.transform, pair_->gt), 5.0);
  const RowMatrixXf narrow = sim.leftCols(sim.cols() - 1);
  EXPECT_EQ(Search(src, ref, narrow, *first, false).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(PoseSearchTest, APoseThatLeavesTooFewConsistentPairsIsNotFeasible) {
  const SceneFeatures src = World(pair_->source);
  const SceneFeatures ref = World(pair_->reference);
  const RowMatrixXf sim = TruePairSimilarities(src, ref);
  auto first = AssignedUnder(sim, src, ref, pair_->gt);
  ASSERT_TRUE(first.ok());
  // No pair is similar enough to be assigned (every similarity below the floor): no start,
  // turned or not, leaves a consistent pair.
  const RowMatrixXf unlike = RowMatrixXf::Constant(sim.rows(), sim.cols(), 0.1F);
  PoseSearchConfig one;
  one.hypotheses = 1;
  auto found = Search(src, ref, unlike, *first, false, one);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_FALSE(found->found);
  EXPECT_EQ(found->chosen, -1);
  ASSERT_EQ(found->hypotheses.size(), 1U);
  EXPECT_FALSE(found->hypotheses[0].feasible);
}

}  // namespace
}  // namespace sgalign
