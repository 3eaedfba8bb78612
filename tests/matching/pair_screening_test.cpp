#include "sgalign/matching/pair_screening.h"

#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

// A scene whose objects are the unit vectors `axes` of an 8-d space (one object per axis).
ScreeningEmbedding SceneOfAxes(const std::vector<int>& axes) {
  RowMatrixXf rows = RowMatrixXf::Zero(static_cast<Eigen::Index>(axes.size()), 8);
  for (std::size_t i = 0; i < axes.size(); ++i) rows(static_cast<Eigen::Index>(i), axes[i]) = 2.F;
  return MakeScreeningEmbedding(rows);
}

std::vector<const ScreeningEmbedding*> Pointers(const std::vector<ScreeningEmbedding>& s) {
  std::vector<const ScreeningEmbedding*> out;
  for (const ScreeningEmbedding& e : s) out.push_back(&e);
  return out;
}

TEST(PairScreening, ScoreIsTheShareOfObjectsWhoseBestMatchIsInTheOtherScene) {
  const ScreeningEmbedding a = SceneOfAxes({0, 1, 2});
  EXPECT_FLOAT_EQ(PairAlignmentScore(a, SceneOfAxes({0, 1, 2})), 1.F);
  EXPECT_FLOAT_EQ(PairAlignmentScore(a, SceneOfAxes({5, 6, 7})), 0.F);
  // 0 and 1 shared: 2 of a's 3 rows and 2 of b's 4 rows find their best in the other scene.
  EXPECT_FLOAT_EQ(PairAlignmentScore(a, SceneOfAxes({0, 1, 6, 7})), 4.F / 7.F);
  EXPECT_FLOAT_EQ(PairAlignmentScore(SceneOfAxes({0, 1, 6, 7}), a), 4.F / 7.F);  // symmetric
}

TEST(PairScreening, KeepsEachScenesBestPartnersAndEveryPairAboveTheThreshold) {
  // A chain of rooms: scene i shares axes with i - 1 and i + 1 only, more with i + 1.
  std::vector<ScreeningEmbedding> scenes = {SceneOfAxes({0, 1, 2}), SceneOfAxes({1, 2, 3}),
                                            SceneOfAxes({3, 4, 5}), SceneOfAxes({4, 5, 6}),
                                            SceneOfAxes({7})};
  PairScreeningConfig config;
  config.top_k = 1;
  config.min_score = 2.F;  // none by score
  auto top1 = ScreenPairs(Pointers(scenes), config);
  ASSERT_TRUE(top1.ok()) << top1.status().ToString();
  EXPECT_EQ(top1->screened_pairs, 10);
  std::set<std::pair<int, int>> got;
  for (const ScreenedPair& p : top1->candidates) {
    EXPECT_LT(p.a, p.b);
    got.emplace(p.a, p.b);
  }
  EXPECT_EQ(got.size(), top1->candidates.size());  // each pair once
  EXPECT_TRUE(got.contains({0, 1}));
  EXPECT_TRUE(got.contains({2, 3}));
  // Scene 4 shares nothing: its best partner (a tie, the lowest index) is still kept.
  EXPECT_TRUE(got.contains({0, 4}));
  EXPECT_EQ(got.size(), 3U);

  config.top_k = 0;
  config.min_score = 0.5F;
  auto above = ScreenPairs(Pointers(scenes), config);
  ASSERT_TRUE(above.ok());
  for (const ScreenedPair& p : above->candidates) {
    EXPECT_GE(p.score, 0.5F);
    EXPECT_FLOAT_EQ(p.score, PairAlignmentScore(scenes[static_cast<std::size_t>(p.a)],
                                                scenes[static_cast<std::size_t>(p.b)]));
  }
  EXPECT_EQ(above->candidates.size(), 2U);  // (0, 1) and (2, 3): 4 of 6 objects each
}

TEST(PairScreening, BadInputIsInvalidArgument) {
  const ScreeningEmbedding a = SceneOfAxes({0, 1});
  ScreeningEmbedding empty;
  std::vector<const ScreeningEmbedding*> with_empty = {&a, &empty};
  EXPECT_EQ(ScreenPairs(with_empty, {}).status().code(), StatusCode::kInvalidArgument);
  const ScreeningEmbedding wide = MakeScreeningEmbedding(RowMatrixXf::Ones(2, 9));
  std::vector<const ScreeningEmbedding*> widths = {&a, &wide};
  EXPECT_EQ(ScreenPairs(widths, {}).status().code(), StatusCode::kInvalidArgument);
  PairScreeningConfig negative;
  negative.top_k = -1;
  std::vector<const ScreeningEmbedding*> one = {&a};
  EXPECT_EQ(ScreenPairs(one, negative).status().code(), StatusCode::kInvalidArgument);
  auto single = ScreenPairs(one, {});
  ASSERT_TRUE(single.ok());
  EXPECT_EQ(single->screened_pairs, 0);
  EXPECT_TRUE(single->candidates.empty());
}

}  // namespace
}  // namespace sgalign
