#include "sgalign/preprocess/convex_hull.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

constexpr float kTol = 1e-5F;

void ExpectNear(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float tol = kTol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

TEST(ConvexHullTest, CubeWithInteriorAndFacePointsHasItsCentre) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 8; ++i) {
    pts.emplace_back(i & 1 ? 3.0F : 1.0F, i & 2 ? 2.0F : 0.0F, i & 4 ? 1.0F : -1.0F);
  }
  std::mt19937 gen(1);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  // Many interior points crowded in one corner would drag a plain mean; not the hull's.
  for (int i = 0; i < 500; ++i) pts.emplace_back(1.0F + 0.3F * u(gen), 0.3F * u(gen), -1.0F + 0.3F * u(gen));
  for (int i = 0; i < 100; ++i) pts.emplace_back(1.0F + 2.0F * u(gen), 2.0F * u(gen), 1.0F);  // top face
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok()) << h.status().ToString();
  EXPECT_EQ(h->shape, HullShape::kPolyhedron);
  EXPECT_EQ(h->num_vertices, 8);
  ExpectNear(h->barycentre, Eigen::Vector3f(2.0F, 1.0F, 0.0F));
}

TEST(ConvexHullTest, RotatedCubeWithRoundedFacePointsHasEightVertices) {
  // Float rounding puts face points a few 1e-7 m off their face; they are still no corners.
  const Eigen::Matrix3f r =
      (Eigen::AngleAxisf(0.7F, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(0.3F, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3f t(5.0F, -3.0F, 1.0F);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 8; ++i) {
    pts.push_back(r * Eigen::Vector3f(i & 1 ? 1.0F : 0.0F, i & 2 ? 1.0F : 0.0F, i & 4 ? 1.0F : 0.0F) + t);
  }
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  for (int i = 0; i < 600; ++i) {
    Eigen::Vector3f p(u(gen), u(gen), u(gen));
    p[i % 3] = (i / 3) % 2 == 0 ? 0.0F : 1.0F;
    pts.push_back(r * p + t);
  }
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->shape, HullShape::kPolyhedron);
  EXPECT_EQ(h->num_vertices, 8);
  ExpectNear(h->barycentre, r * Eigen::Vector3f(0.5F, 0.5F, 0.5F) + t, 1e-5F);
}

TEST(ConvexHullTest, TetrahedronWithInteriorPointsIsTheMeanOfItsFourVertices) {
  const std::vector<Eigen::Vector3f> corners{{0, 0, 0}, {4, 0, 0}, {0, 2, 0}, {0, 0, 1}};
  std::vector<Eigen::Vector3f> pts = corners;
  std::mt19937 gen(2);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  for (int i = 0; i < 300; ++i) {
    float a = u(gen), b = u(gen), c = u(gen);
    if (a + b + c > 1.0F) { a *= 0.3F; b *= 0.3F; c *= 0.3F; }
    pts.push_back(a * corners[1] + b * corners[2] + c * corners[3]);
  }
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->num_vertices, 4);
  ExpectNear(h->barycentre, Eigen::Vector3f(1.0F, 0.5F, 0.25F));
}

TEST(ConvexHullTest, DuplicatedVerticesCountOnce) {
  std::vector<Eigen::Vector3f> pts;
  for (int k = 0; k < 5; ++k) {
    pts.emplace_back(0, 0, 0);
    pts.emplace_back(4, 0, 0);
    pts.emplace_back(0, 2, 0);
  }
  pts.emplace_back(0, 0, 1);
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->num_vertices, 4);
  ExpectNear(h->barycentre, Eigen::Vector3f(1.0F, 0.5F, 0.25F));
}

TEST(ConvexHullTest, CoplanarPointsUseThePolygonCorners) {
  // A 2 x 1 rectangle in a tilted plane, with points inside and on its edges.
  const Eigen::Vector3f origin(1.0F, -2.0F, 0.5F);
  const Eigen::Vector3f u_axis = Eigen::Vector3f(1.0F, 1.0F, 0.0F).normalized();
  const Eigen::Vector3f v_axis = Eigen::Vector3f(-1.0F, 1.0F, 1.0F).normalized();
  std::vector<Eigen::Vector3f> pts;
  for (const auto& [a, b] : {std::pair{0.0F, 0.0F}, {2.0F, 0.0F}, {2.0F, 1.0F}, {0.0F, 1.0F}}) {
    pts.push_back(origin + a * u_axis + b * v_axis);
  }
  for (int i = 0; i <= 20; ++i) {
    const float t = static_cast<float>(i) / 20.0F;
    pts.push_back(origin + 2.0F * t * u_axis);                       // bottom edge
    pts.push_back(origin + 0.2F * t * u_axis + 0.1F * t * v_axis);   // crowded interior
  }
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->shape, HullShape::kPolygon);
  EXPECT_EQ(h->num_vertices, 4);
  ExpectNear(h->barycentre, origin + 1.0F * u_axis + 0.5F * v_axis);
}

TEST(ConvexHullTest, CollinearPointsUseTheSegmentEnds) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 50; ++i) pts.emplace_back(1.0F + 0.01F * static_cast<float>(i * i % 50), 2.0F, 3.0F);
  pts.emplace_back(0.0F, 2.0F, 3.0F);
  pts.emplace_back(4.0F, 2.0F, 3.0F);
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->shape, HullShape::kSegment);
  ExpectNear(h->barycentre, Eigen::Vector3f(2.0F, 2.0F, 3.0F));
}

TEST(ConvexHullTest, FewerThanFourPointsHaveADefinedAnswer) {
  const std::vector<Eigen::Vector3f> one{{1, 2, 3}};
  const std::vector<Eigen::Vector3f> two{{0, 0, 0}, {2, 2, 2}};
  const std::vector<Eigen::Vector3f> three{{0, 0, 0}, {3, 0, 0}, {0, 3, 0}};
  ExpectNear(ConvexHullBarycentre(one)->barycentre, Eigen::Vector3f(1, 2, 3));
  ExpectNear(ConvexHullBarycentre(two)->barycentre, Eigen::Vector3f(1, 1, 1));
  auto t = ConvexHullBarycentre(three);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->shape, HullShape::kPolygon);
  ExpectNear(t->barycentre, Eigen::Vector3f(1, 1, 0));
}

TEST(ConvexHullTest, AllPointsEqualGiveThatPoint) {
  const std::vector<Eigen::Vector3f> same(60, Eigen::Vector3f(-1.5F, 0.25F, 7.0F));
  auto h = ConvexHullBarycentre(same);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->shape, HullShape::kPoint);
  ExpectNear(h->barycentre, Eigen::Vector3f(-1.5F, 0.25F, 7.0F));
}

TEST(ConvexHullTest, NearlyFlatNoisyWallIsStillAHull) {
  // A wall-like slab 4 m x 2.5 m x 2 mm: thin but genuinely 3-D.
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 4000; ++i) pts.emplace_back(4.0F * u(gen), 0.002F * u(gen), 2.5F * u(gen));
  auto h = ConvexHullBarycentre(pts);
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(h->barycentre.x(), 2.0F, 0.2F);
  EXPECT_NEAR(h->barycentre.z(), 1.25F, 0.2F);
}

TEST(ConvexHullTest, TranslatingThePointsTranslatesTheBarycentre) {
  std::mt19937 gen(4);
  std::uniform_real_distribution<float> u(-1.0F, 1.0F);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 400; ++i) pts.emplace_back(u(gen), u(gen), 0.5F * u(gen));
  const Eigen::Vector3f shift(10.0F, -20.0F, 3.0F);
  std::vector<Eigen::Vector3f> moved = pts;
  for (auto& p : moved) p += shift;
  auto a = ConvexHullBarycentre(pts);
  auto b = ConvexHullBarycentre(moved);
  ASSERT_TRUE(a.ok() && b.ok());
  ExpectNear(b->barycentre, a->barycentre + shift, 1e-4F);
}

TEST(ConvexHullTest, RejectsEmptyAndNonFiniteInput) {
  EXPECT_EQ(ConvexHullBarycentre({}).status().code(), StatusCode::kInvalidArgument);
  std::vector<Eigen::Vector3f> bad{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, NAN}};
  EXPECT_EQ(ConvexHullBarycentre(bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
