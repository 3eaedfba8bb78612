// Helpers shared by the model tests: temporary directories and random scenes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "sgalign/model/model_weights.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign::model::testing {

// A fresh directory under the system's temporary directory, removed on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "sgalign-model-";
    if (info != nullptr) name += std::string(info->test_suite_name()) + "-" + info->name();
    path_ = std::filesystem::temp_directory_path() /
            (name + "-" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A scene of n objects with P points each, points spread over a few metres around `offset`,
// random structure offsets, small relationship histograms, sparse attribute bags and a ring of
// edges plus a few chords.
inline SceneFeatures RandomScene(std::uint32_t seed, int n, int num_points, int vocab_size,
                                 const Eigen::Vector3f& offset = Eigen::Vector3f::Zero()) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0F, 1.0F);
  SceneFeatures scene;
  scene.scene_id = "scene-" + std::to_string(seed);
  scene.num_points = num_points;
  scene.points.resize(static_cast<Eigen::Index>(n) * num_points, 3);
  for (int o = 0; o < n; ++o) {
    scene.object_ids.push_back(10 + o);
    const Eigen::Vector3f centre(2.0F * unit(rng), 2.0F * unit(rng), unit(rng) + 1.0F);
    for (int p = 0; p < num_points; ++p) {
      const Eigen::Vector3f q = offset + centre + 0.3F * Eigen::Vector3f(unit(rng), unit(rng),
                                                                          unit(rng));
      scene.points.row(static_cast<Eigen::Index>(o) * num_points + p) = q.transpose();
    }
  }
  scene.centre = scene.points.colwise().mean().transpose();
  scene.structure.resize(n, 3);
  for (int o = 0; o < n; ++o) {
    scene.structure.row(o) << 2.0F * unit(rng), 2.0F * unit(rng), 0.5F * unit(rng);
  }
  scene.relationships = RowMatrixXf::Zero(n, kRelationshipDims);
  scene.attributes = RowMatrixXf::Zero(n, vocab_size);
  std::uniform_int_distribution<int> predicate(0, kRelationshipDims - 1);
  std::uniform_int_distribution<int> word(0, vocab_size - 1);
  for (int o = 0; o < n; ++o) {
    for (int k = 0; k < 3; ++k) scene.relationships(o, predicate(rng)) += 1.0F;
    for (int k = 0; k < 2; ++k) scene.attributes(o, word(rng)) = 1.0F;
  }
  for (int o = 0; o < n && n > 1; ++o) scene.edges.push_back({o, (o + 1) % n});
  for (int o = 0; o + 3 < n; o += 3) scene.edges.push_back({o + 3, o});
  return scene;
}

}  // namespace sgalign::model::testing
