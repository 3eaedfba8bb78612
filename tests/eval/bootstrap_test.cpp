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

TEST(GroupedSums, PairedDifferenceCancelsWhatTheRoomsShare) {
  // 12 rooms of very different difficulty (ratios 0.1 .. 0.9). `better` gains 0.02 in every
  // room: the paired interval is that gain exactly, although the unpaired intervals of the two
  // overlap almost entirely.
  GroupedSums base, better, noisy;
  for (int r = 0; r < 12; ++r) {
    const std::string room = "room" + std::to_string(r);
    const double p = 0.1 + 0.8 * r / 11.0;
    base.Add(room, 100.0 * p, 100.0);
    better.Add(room, 100.0 * (p + 0.02), 100.0);
    // Gains +0.04 in half the rooms and loses 0.04 in the other half: no significant change.
    noisy.Add(room, 100.0 * (p + (r % 2 == 0 ? 0.04 : -0.04)), 100.0);
  }
  const Interval gain = better.DifferenceBootstrap95(base);
  EXPECT_NEAR(gain[0], 0.02, 1e-9);
  EXPECT_NEAR(gain[1], 0.02, 1e-9);
  const Interval a = base.Bootstrap95();
  const Interval b = better.Bootstrap95();
  EXPECT_LT(b[0], a[1]);  // unpaired: the intervals overlap
  const Interval none = noisy.DifferenceBootstrap95(base);
  EXPECT_LT(none[0], 0.0);
  EXPECT_GT(none[1], 0.0);
  EXPECT_EQ(base.DifferenceBootstrap95(base), (Interval{0.0, 0.0}));
  // A room only one side measured counts as empty on the other; nothing at all: {0, 0}.
  GroupedSums extra = better;
  extra.Add("room-only-here", 0.0, 100.0);
  EXPECT_LT(extra.DifferenceBootstrap95(base)[1], 0.02 + 1e-9);
  EXPECT_EQ(GroupedSums().DifferenceBootstrap95(GroupedSums()), (Interval{0.0, 0.0}));
}

}  // namespace
}  // namespace sgalign
