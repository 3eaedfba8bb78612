#include "sgalign/preprocess/structure_graph.h"

#include <gtest/gtest.h>

namespace sgalign {
namespace {

using Edge = std::array<std::int32_t, 2>;

TEST(RootObjectTest, IsTheObjectInTheMostRelationships) {
  // Row 2 is in three triples (twice as subject, once as object), row 0 in two.
  const std::vector<RowRelationship> rels{{2, 0, 1}, {2, 1, 3}, {0, 2, 4}};
  const std::vector<std::int32_t> ids{10, 11, 12};
  EXPECT_EQ(RootObjectRow(rels, ids), 2);
}

TEST(RootObjectTest, TiesGoToTheLowestObjectIdNotTheLowestRow) {
  // Rows 0 and 1 both in two triples; row 1 has the lower id.
  const std::vector<RowRelationship> rels{{0, 1, 1}, {1, 0, 2}};
  const std::vector<std::int32_t> ids{30, 7, 5};
  EXPECT_EQ(RootObjectRow(rels, ids), 1);
}

TEST(RootObjectTest, WithoutRelationshipsIsTheLowestId) {
  const std::vector<std::int32_t> ids{9, 4, 6};
  EXPECT_EQ(RootObjectRow({}, ids), 1);
  EXPECT_EQ(RootObjectRow({}, {}), -1);
}

TEST(RootObjectTest, SeveralPredicatesOnOnePairCountEach) {
  // Row 1: three predicates towards row 0 (which has a higher id). Row 2: two partners.
  const std::vector<RowRelationship> rels{{1, 0, 1}, {1, 0, 2}, {1, 0, 3}, {2, 3, 1}, {2, 4, 1}};
  const std::vector<std::int32_t> ids{9, 1, 2, 3, 4};
  EXPECT_EQ(RootObjectRow(rels, ids), 1);
}

TEST(StructureEdgesTest, RelationshipEdgesAreDirectedDeduplicatedWithoutSelfLoops) {
  const std::vector<RowRelationship> rels{{0, 1, 1}, {0, 1, 2}, {1, 0, 3}, {2, 2, 4}, {2, 0, 5}};
  const auto edges = StructureGraphEdges(rels, 3, StructureEdges::kRelationships);
  EXPECT_EQ(edges, (std::vector<Edge>{{0, 1}, {1, 0}, {2, 0}}));
}

TEST(StructureEdgesTest, CompleteGraphHasEveryOrderedPair) {
  const auto edges = StructureGraphEdges({}, 3, StructureEdges::kComplete);
  EXPECT_EQ(edges, (std::vector<Edge>{{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}}));
  EXPECT_EQ(StructureGraphEdges({}, 30, StructureEdges::kComplete).size(), 30U * 29U);
}

TEST(StructureEdgesTest, ModeNamesRoundTrip) {
  for (auto mode : {StructureEdges::kRelationships, StructureEdges::kComplete}) {
    EXPECT_EQ(ParseStructureEdges(StructureEdgesName(mode)), mode);
  }
  EXPECT_FALSE(ParseStructureEdges("knn").has_value());
}

TEST(StructureFeaturesTest, AreRootBarycentreMinusEachBarycentre) {
  const std::vector<Eigen::Vector3f> c{{1, 2, 3}, {0, 0, 0}, {-1, 4, 2}};
  const RowPoints f = StructureFeatures(c, 2);
  ASSERT_EQ(f.rows(), 3);
  EXPECT_EQ(f.row(0), Eigen::RowVector3f(-2, 2, -1));
  EXPECT_EQ(f.row(1), Eigen::RowVector3f(-1, 4, 2));
  EXPECT_EQ(f.row(2), Eigen::RowVector3f(0, 0, 0));
}

}  // namespace
}  // namespace sgalign
