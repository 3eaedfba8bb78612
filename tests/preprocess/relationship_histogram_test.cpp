#include "sgalign/preprocess/relationship_histogram.h"

#include <gtest/gtest.h>

#include "sgalign/core/predicates.h"

namespace sgalign {
namespace {

int P(std::string_view name) { return *PredicateIndex(name); }

TEST(RelationshipHistogramTest, HasOneRowPerObjectAndFortyOneColumns) {
  const RowMatrixXf h = RelationshipHistogram({}, 4);
  EXPECT_EQ(h.rows(), 4);
  EXPECT_EQ(h.cols(), 41);
  EXPECT_EQ(h.sum(), 0.0F);
}

TEST(RelationshipHistogramTest, SeveralPredicatesOnOnePairEachCountAtTheirOwnIndex) {
  // chair(0) is "standing on", "close by" and "lower than" the table(1); table is "bigger than".
  const std::vector<RowRelationship> rels{{0, 1, P("standing on")},
                                          {0, 1, P("close by")},
                                          {0, 1, P("lower than")},
                                          {1, 0, P("bigger than")}};
  const RowMatrixXf h = RelationshipHistogram(rels, 2);
  EXPECT_EQ(h(0, P("standing on")), 1.0F);
  EXPECT_EQ(h(0, P("close by")), 1.0F);
  EXPECT_EQ(h(0, P("lower than")), 1.0F);
  EXPECT_EQ(h.row(0).sum(), 3.0F);
  EXPECT_EQ(h(1, P("bigger than")), 1.0F);
  EXPECT_EQ(h.row(1).sum(), 1.0F);
}

TEST(RelationshipHistogramTest, OutgoingCountsForTheSubjectByDefault) {
  const std::vector<RowRelationship> rels{{0, 1, P("left")}, {2, 1, P("left")}};
  const RowMatrixXf h = RelationshipHistogram(rels, 3);
  EXPECT_EQ(h(0, P("left")), 1.0F);
  EXPECT_EQ(h(2, P("left")), 1.0F);
  EXPECT_EQ(h.row(1).sum(), 0.0F);
}

TEST(RelationshipHistogramTest, IncomingAndBothDirections) {
  const std::vector<RowRelationship> rels{{0, 1, P("left")}, {2, 1, P("left")}, {1, 0, P("right")}};
  const RowMatrixXf in = RelationshipHistogram(rels, 3, {HistogramDirection::kIncoming, false});
  EXPECT_EQ(in(1, P("left")), 2.0F);
  EXPECT_EQ(in(0, P("right")), 1.0F);
  EXPECT_EQ(in.row(2).sum(), 0.0F);
  const RowMatrixXf both = RelationshipHistogram(rels, 3, {HistogramDirection::kBoth, false});
  EXPECT_EQ(both(1, P("left")), 2.0F);
  EXPECT_EQ(both(1, P("right")), 1.0F);
  EXPECT_EQ(both(0, P("left")), 1.0F);
  EXPECT_EQ(both(0, P("right")), 1.0F);
  EXPECT_EQ(both.sum(), 6.0F);
}

TEST(RelationshipHistogramTest, ReferenceNoneSupplementCountsUnrelatedOtherObjects) {
  // 4 objects; row 0 relates to row 1 twice (two predicates) and to row 2 once.
  const std::vector<RowRelationship> rels{{0, 1, P("left")}, {0, 1, P("close by")},
                                          {0, 2, P("front")}};
  const RowMatrixXf h = RelationshipHistogram(rels, 4, {HistogramDirection::kOutgoing, true});
  EXPECT_EQ(h(0, 0), 1.0F);  // only row 3 unrelated
  EXPECT_EQ(h(1, 0), 3.0F);  // row 1 has no outgoing relationship
  EXPECT_EQ(h(0, P("left")), 1.0F);
  EXPECT_EQ(h.row(0).sum(), 4.0F);
}

TEST(RelationshipHistogramTest, DirectionNamesRoundTrip) {
  for (auto d : {HistogramDirection::kOutgoing, HistogramDirection::kIncoming,
                 HistogramDirection::kBoth}) {
    EXPECT_EQ(ParseHistogramDirection(HistogramDirectionName(d)), d);
  }
  EXPECT_FALSE(ParseHistogramDirection("sideways").has_value());
}

}  // namespace
}  // namespace sgalign
