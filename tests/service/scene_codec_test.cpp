#include "service/api/scene_codec.h"

#include <gtest/gtest.h>

#include "tests/service/test_scenes.h"

namespace sgalign::service {
namespace {

using testing::MakeScene;

TEST(SceneCodec, ProtoRoundTripKeepsEveryField) {
  SceneGraph scene = MakeScene("scan-1", 3);
  scene.objects[0].nyu40 = 5;
  scene.objects[0].affordances = {"sitting"};
  scene.scan_cloud = ScanCloud{scene.objects[0].points, std::vector<std::int32_t>(8, 1)};
  v1::SceneGraph proto;
  SceneToProto(scene, &proto);
  EXPECT_EQ(proto.objects(0).points().xyz_size(), 8 * 3);  // packed xyz
  EXPECT_EQ(proto.objects(0).points().rgb().size(), 8U * 3);
  auto back = SceneFromProto(proto);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(CanonicalSceneBytes(*back), CanonicalSceneBytes(scene));
}

TEST(SceneCodec, SceneRefIgnoresObjectAndRelationshipOrder) {
  SceneGraph a = MakeScene("scan-1", 4);
  SceneGraph b = a;
  std::reverse(b.objects.begin(), b.objects.end());
  std::reverse(b.relationships.begin(), b.relationships.end());
  Canonicalize(&a);
  Canonicalize(&b);
  EXPECT_EQ(SceneRefOf(a), SceneRefOf(b));
  EXPECT_TRUE(IsWellFormedSceneRef(SceneRefOf(a)));
}

TEST(SceneCodec, SceneRefChangesWithAnyPoint) {
  SceneGraph a = MakeScene("scan-1", 4);
  SceneGraph b = a;
  b.objects[2].points.xyz[3].x() += 1e-6F;
  EXPECT_NE(SceneRefOf(a), SceneRefOf(b));
}

TEST(SceneCodec, MalformedPackedArraysAreRejectedWithTheObject) {
  v1::SceneGraph proto;
  SceneToProto(MakeScene("scan-1", 2), &proto);
  proto.mutable_objects(1)->mutable_points()->add_xyz(1.F);  // 3n + 1 values
  auto bad = SceneFromProto(proto);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("object 2"), std::string::npos);

  SceneToProto(MakeScene("scan-1", 2), &proto);
  proto.mutable_objects(0)->mutable_points()->mutable_rgb()->push_back('x');
  EXPECT_EQ(SceneFromProto(proto).status().code(), StatusCode::kInvalidArgument);
}

TEST(SceneCodec, StoredSceneDecodesToTheSameScene) {
  SceneGraph scene = MakeScene("scan-2", 3);
  auto back = DecodeStoredScene(EncodeStoredScene(scene));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(SceneRefOf(*back), SceneRefOf(scene));
  EXPECT_EQ(DecodeStoredScene("\xff\xff garbage").status().code(), StatusCode::kDataLoss);
}

TEST(SceneCodec, Sha256MatchesTheStandardTestVector) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace sgalign::service
