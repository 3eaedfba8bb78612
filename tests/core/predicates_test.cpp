#include "sgalign/core/predicates.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

TEST(PredicatesTest, ListMatchesThe3dssgReferenceFileLineByLine) {
  std::ifstream in(std::string(SGALIGN_SHARED_DIR) + "/reference/3dssg-relationships41.txt");
  if (!in) GTEST_SKIP() << "reference predicate list not available";
  std::string line;
  int index = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ASSERT_LT(index, kNumPredicates);
    EXPECT_EQ(kPredicates[static_cast<std::size_t>(index)], line) << "line " << index;
    ++index;
  }
  EXPECT_EQ(index, kNumPredicates);
}

TEST(PredicatesTest, IndexLookupFindsNamesAndRejectsUnknown) {
  EXPECT_EQ(PredicateIndex("none"), 0);
  EXPECT_EQ(PredicateIndex("standing on"), 15);
  EXPECT_EQ(PredicateIndex("more comfortable than"), 40);
  EXPECT_FALSE(PredicateIndex("flying over").has_value());
  EXPECT_FALSE(IsValidPredicate(41));
  EXPECT_FALSE(IsValidPredicate(-1));
}

}  // namespace
}  // namespace sgalign
