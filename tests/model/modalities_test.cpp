#include "sgalign/model/modalities.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sgalign::model {
namespace {

TEST(ModalitiesTest, ParsesCommaAndPlusListsInAnyOrderAndCase) {
  EXPECT_EQ(Modalities::Parse("P,S,R,A").value(), Modalities::All());
  EXPECT_EQ(Modalities::Parse("P+S").value().ToString(), "P,S");
  EXPECT_EQ(Modalities::Parse(" a , p ").value().ToString(), "P,A");
  EXPECT_EQ(Modalities::Parse("R").value(), Modalities::Of(Modality::kRelationship));
}

TEST(ModalitiesTest, FormatsInBlockOrder) {
  EXPECT_EQ(Modalities::All().ToString(), "P,S,R,A");
  EXPECT_EQ(Modalities::Of(Modality::kAttribute).With(Modality::kStructure).ToString(), "S,A");
  EXPECT_EQ(Modalities().ToString(), "");
}

TEST(ModalitiesTest, RejectsEmptyUnknownRepeatedAndEmptyItems) {
  for (const char* text : {"", " ", "P,X", "P,P", "P,,S", "PS", "P,"}) {
    StatusOr<Modalities> m = Modalities::Parse(text);
    EXPECT_FALSE(m.ok()) << text;
    EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument) << text;
  }
  EXPECT_THAT(Modalities::Parse("P,P").status().message(), ::testing::HasSubstr("repeated"));
}

TEST(ModalitiesTest, BlockIndexCountsEnabledModalitiesBefore) {
  const Modalities m = Modalities::Parse("P,R,A").value();
  EXPECT_EQ(m.count(), 3);
  EXPECT_EQ(m.BlockIndex(Modality::kObject), 0);
  EXPECT_EQ(m.BlockIndex(Modality::kRelationship), 1);
  EXPECT_EQ(m.BlockIndex(Modality::kAttribute), 2);
  EXPECT_TRUE(m.IsSubsetOf(Modalities::All()));
  EXPECT_FALSE(Modalities::All().IsSubsetOf(m));
}

}  // namespace
}  // namespace sgalign::model
