#include "sgalign/io/class_names.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sgalign/io/load_any.h"
#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::TestData;

TEST(ClassNames, ListsHaveTheirPublicLengthsAndEnds) {
  ASSERT_EQ(Nyu40ClassNames().size(), 40U);
  ASSERT_EQ(Eigen13ClassNames().size(), 13U);
  ASSERT_EQ(Rio27ClassNames().size(), 27U);
  EXPECT_EQ(Nyu40ClassNames().front(), "wall");
  EXPECT_EQ(Nyu40ClassNames().back(), "otherprop");
  EXPECT_EQ(Eigen13ClassNames().front(), "bed");
  EXPECT_EQ(Eigen13ClassNames().back(), "window");
  EXPECT_EQ(Rio27ClassNames().front(), "wall");
  EXPECT_EQ(Rio27ClassNames().back(), "blanket");
}

TEST(ClassNames, IdsIndexTheListsFromOne) {
  EXPECT_EQ(Nyu40ClassName(5), "chair");
  EXPECT_EQ(Nyu40ClassName(24), "refridgerator");  // the list's own spelling
  EXPECT_EQ(Nyu40ClassName(32), "night stand");
  EXPECT_EQ(Eigen13ClassName(11), "tv");
  EXPECT_EQ(Rio27ClassName(16), "fridge");
  EXPECT_EQ(Rio27ClassName(26), "object");
  for (const std::int32_t out_of_range : {0, -1, 41, 255}) {
    EXPECT_FALSE(Nyu40ClassName(out_of_range).has_value()) << out_of_range;
  }
  EXPECT_FALSE(Eigen13ClassName(14).has_value());
  EXPECT_FALSE(Rio27ClassName(28).has_value());
}

TEST(ObjectLabelFromClassIds, PrefersNyu40ThenRio27ThenEigen13ThenTheGlobalId) {
  EXPECT_EQ(ObjectLabelFromClassIds(
                {.global_id = 5, .nyu40 = 5, .eigen13 = 4, .rio27 = 5, .has_global_id = true}),
            "chair");
  EXPECT_EQ(ObjectLabelFromClassIds(
                {.global_id = 5, .nyu40 = 0, .eigen13 = 4, .rio27 = 16, .has_global_id = true}),
            "fridge");
  EXPECT_EQ(ObjectLabelFromClassIds(
                {.global_id = 5, .nyu40 = 77, .eigen13 = 2, .rio27 = 99, .has_global_id = true}),
            "books");
  EXPECT_EQ(ObjectLabelFromClassIds({.global_id = 188, .has_global_id = true}), "object-188");
  EXPECT_EQ(ObjectLabelFromClassIds({}), "object");
}

// A real data.npy (the reference dump's dtype) whose objects exercise every fallback.
TEST(ObjectLabelFromClassIds, DataNpyObjectsGetTheirClassNames) {
  auto in = LoadAnyInput(TestData("io/class-fallbacks.npy"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  ASSERT_EQ(in->scenes.size(), 1U);
  std::vector<std::string> labels;
  for (const SceneObject& o : in->scenes[0].objects) labels.push_back(o.label);
  // 1: NYU40 41 is out of range, RIO27 5; 2: only Eigen13 2; 3: nothing in range, globalId 77;
  // 4: NYU40 24.
  EXPECT_EQ(labels, (std::vector<std::string>{"chair", "books", "object-77", "refridgerator"}));
}

}  // namespace
}  // namespace sgalign
