// The 95 % interval by room on inputs whose answer is known.
#include "sgalign/eval/bootstrap.h"

#include <string>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

TEST(GroupedSums, RatioPoolsEveryGroup) {
  GroupedSums s;
  EXPECT_EQ(s.Ratio(), 0.0);
  s.Add("a", 1.0);
  s.Add("a", 0.0);
  s.Add("b", 1.0, 2.0);
  EXPECT_EQ(s.groups(), 2U);
  EXPECT_DOUBLE_EQ(s.Ratio(), 2.0 / 4.0);
}

TEST(GroupedSums, EmptyAndIdenticalGroupsGiveDegenerateIntervals) {
  EXPECT_EQ(GroupedSums().Bootstrap95(), (Interval{0.0, 0.0}));
  GroupedSums same;
  for (const char* g : {"a", "b", "c", "d"}) {
    same.Add(g, 0.75);
    same.Add(g, 0.25);
  }
  const Interval ci = same.Bootstrap95();
  EXPECT_DOUBLE_EQ(ci[0], 0.5);
  EXPECT_DOUBLE_EQ(ci[1], 0.5);
}

TEST(GroupedSums, IntervalHoldsTheRatioAndWidensWithRoomToRoomSpread) {
  // 20 rooms of 10 anchors: half the rooms all right, half all wrong (ratio 0.5, a wide
  // interval), against every room half right (the same ratio, no spread between rooms).
  GroupedSums spread, even;
  for (int r = 0; r < 20; ++r) {
    const std::string room = "room" + std::to_string(r);
    for (int k = 0; k < 10; ++k) {
      spread.Add(room, r % 2 == 0 ? 1.0 : 0.0);
      even.Add(room, k % 2 == 0 ? 1.0 : 0.0);
    }
  }
  const Interval wide = spread.Bootstrap95();
  const Interval none = even.Bootstrap95();
  EXPECT_LT(wide[0], 0.5);
  EXPECT_GT(wide[1], 0.5);
  // Binomial by room: sd = sqrt(0.25 / 20) = 0.112, so the interval is about +-0.22.
  EXPECT_NEAR(wide[1] - wide[0], 2 * 1.96 * 0.1118, 0.08);
  EXPECT_DOUBLE_EQ(none[0], 0.5);
  EXPECT_DOUBLE_EQ(none[1], 0.5);
}

TEST(GroupedSums, MergeEqualsAddingEverythingToOneAndSeedsReproduce) {
  GroupedSums a, b, both;
  for (int i = 0; i < 30; ++i) {
    const std::string room = "r" + std::to_string(i % 7);
    const double v = (i * 37 % 11) / 10.0;
    (i % 2 == 0 ? a : b).Add(room, v);
    both.Add(room, v);
  }
  a.Merge(b);
  EXPECT_DOUBLE_EQ(a.Ratio(), both.Ratio());
  EXPECT_EQ(a.Bootstrap95(), both.Bootstrap95());
  EXPECT_EQ(a.Bootstrap95(500, 7), a.Bootstrap95(500, 7));
}

}  // namespace
}  // namespace sgalign
