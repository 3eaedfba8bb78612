// `sgalign embed` end to end: a feature export written by the pre-processing library, a random
// model file, the binary run as a user runs it; its files compared with the library's Embed().
#include <sys/wait.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/io/npy.h"
#include "sgalign/model/random_init.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/preprocess/feature_export.h"
#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

constexpr int kVocab = 9;
constexpr int kPoints = 64;

struct CommandResult {
  int exit_code = -1;
  std::string stderr_text;
};

class EmbedCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    FeatureSet set;
    set.num_points = kPoints;
    set.vocab_size = kVocab;
    set.vocabulary = "test-vocabulary";
    set.scenes = {testing::RandomScene(1, 5, kPoints, kVocab),
                  testing::RandomScene(2, 4, kPoints, kVocab, Eigen::Vector3f(3, 0, 0)),
                  testing::RandomScene(3, 6, kPoints, kVocab, Eigen::Vector3f(0, -2, 1))};
    set.pairs = {{0, 1, 0.5, {{0, 1}}}, {2, 0, 0.3, {{1, 2}}}};
    ASSERT_TRUE(WriteFeatureSet(features(), set).ok());
    set_ = set;
    RandomInitOptions options;
    options.seed = 8;
    options.vocab_size = kVocab;
    options.num_points = kPoints;
    ASSERT_TRUE(WriteRandomInitModel(model_file(), options).ok());
    model_ = SgalignerModel::Load(model_file()).value();
  }

  std::filesystem::path features() const { return dir_.path() / "features"; }
  std::filesystem::path model_file() const { return dir_.path() / "model.safetensors"; }
  std::filesystem::path out() const { return dir_.path() / "embeddings"; }

  CommandResult Run(const std::string& args) const {
    const auto err = dir_.path() / "stderr.txt";
    const std::string command = fmt::format("'{}' embed {} >'{}' 2>'{}'", SGALIGN_BINARY, args,
                                            (dir_.path() / "stdout.txt").string(), err.string());
    const int status = std::system(command.c_str());
    CommandResult result;
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    result.stderr_text = text.str();
    return result;
  }

  std::string Args(const std::string& extra = "") const {
    return fmt::format("--model '{}' --features '{}' --out '{}' {}", model_file().string(),
                       features().string(), out().string(), extra);
  }

  static RowMatrixXf ReadTable(const std::filesystem::path& file) {
    StatusOr<NpyArray> array = ReadNpy(file);
    EXPECT_TRUE(array.ok()) << array.status().ToString();
    if (!array.ok() || array->shape.size() != 2 || array->descr != "<f4") return {};
    RowMatrixXf m(array->shape[0], array->shape[1]);
    std::memcpy(m.data(), array->data.data(), array->data.size());
    return m;
  }

  // The library's embedding of scene s with the given origin.
  SceneEmbeddings Expected(int s, const Eigen::Vector3f& origin, Modalities enabled) const {
    SceneEmbeddings e;
    EXPECT_TRUE(model_->Embed(set_.scenes[static_cast<std::size_t>(s)], origin, enabled, &e).ok());
    return e;
  }

  testing::TempDir dir_;
  FeatureSet set_;
  std::unique_ptr<SgalignerModel> model_;
};

TEST_F(EmbedCommandTest, WritesEveryScenesRowsWithItsOwnCentreAsOrigin) {
  const CommandResult r = Run(Args());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const RowMatrixXf joint = ReadTable(out() / "joint.npy");
  ASSERT_EQ(joint.rows(), 15);
  ASSERT_EQ(joint.cols(), 400);
  int row = 0;
  for (int s = 0; s < 3; ++s) {
    const SceneFeatures& scene = set_.scenes[static_cast<std::size_t>(s)];
    const SceneEmbeddings e = Expected(s, scene.centre, Modalities::All());
    EXPECT_LE((joint.middleRows(row, e.joint.rows()) - e.joint).cwiseAbs().maxCoeff(), 1e-6F);
    row += scene.num_objects();
  }
  for (const char* k : {"P", "S", "R", "A"}) {
    const RowMatrixXf m = ReadTable(out() / (std::string(k) + ".npy"));
    EXPECT_EQ(m.rows(), 15) << k;
    EXPECT_EQ(m.cols(), 100) << k;
  }
  std::ifstream index_file(out() / "index.json");
  const nlohmann::json index = nlohmann::json::parse(index_file);
  EXPECT_EQ(index["modalities"], "P,S,R,A");
  EXPECT_EQ(index["origin"], "scene-centre");
  ASSERT_EQ(index["blocks"].size(), 3U);
  EXPECT_EQ(index["blocks"][2]["scene"], "scene-3");
  EXPECT_EQ(index["blocks"][2]["row_offset"], 9);
}

TEST_F(EmbedCommandTest, PairOriginEmbedsEachPairWithItsSourceCentre) {
  const CommandResult r = Run(Args("--pair-origin"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const RowMatrixXf joint = ReadTable(out() / "joint.npy");
  ASSERT_EQ(joint.rows(), 5 + 4 + 6 + 5);
  // Pair 1 = (scene 2 -> scene 0): rows 9..14 are scene 2, rows 15..19 scene 0, both with
  // scene 2's centre.
  const Eigen::Vector3f origin = set_.scenes[2].centre;
  EXPECT_LE((joint.middleRows(9, 6) - Expected(2, origin, Modalities::All()).joint)
                .cwiseAbs().maxCoeff(), 1e-6F);
  EXPECT_LE((joint.middleRows(15, 5) - Expected(0, origin, Modalities::All()).joint)
                .cwiseAbs().maxCoeff(), 1e-6F);
  std::ifstream index_file(out() / "index.json");
  const nlohmann::json index = nlohmann::json::parse(index_file);
  EXPECT_EQ(index["blocks"][3]["pair"], 1);
  EXPECT_EQ(index["blocks"][3]["role"], "ref");
}

TEST_F(EmbedCommandTest, SubsetOfModalitiesWritesOnlyTheirFiles) {
  const CommandResult r = Run(Args("--modalities P+S"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(ReadTable(out() / "joint.npy").cols(), 200);
  EXPECT_TRUE(std::filesystem::exists(out() / "S.npy"));
  EXPECT_FALSE(std::filesystem::exists(out() / "R.npy"));
}

TEST_F(EmbedCommandTest, ThreadCountDoesNotChangeTheResult) {
  ASSERT_EQ(Run(Args()).exit_code, 0);
  const RowMatrixXf one = ReadTable(out() / "joint.npy");
  ASSERT_EQ(Run(Args("--threads 3")).exit_code, 0);
  EXPECT_EQ(ReadTable(out() / "joint.npy"), one);
}

TEST_F(EmbedCommandTest, BadModalitiesAreAUsageError) {
  const CommandResult r = Run(Args("--modalities P,X"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.stderr_text, ::testing::HasSubstr("not one of P, S, R, A"));
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(EmbedCommandTest, VocabularyMismatchFailsBeforeWritingAnything) {
  RandomInitOptions options;
  options.vocab_size = kVocab + 1;
  options.num_points = kPoints;
  ASSERT_TRUE(WriteRandomInitModel(model_file(), options).ok());
  const CommandResult r = Run(Args());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.stderr_text, ::testing::HasSubstr("9 attribute words, the model 10"));
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(EmbedCommandTest, MissingInputsAreNamed) {
  CommandResult r = Run(fmt::format("--model '{}' --features '{}' --out '{}'",
                                    (dir_.path() / "absent.safetensors").string(),
                                    features().string(), out().string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.stderr_text, ::testing::HasSubstr("absent.safetensors"));
  r = Run(fmt::format("--model '{}' --features '{}' --out '{}'", model_file().string(),
                      (dir_.path() / "no-features").string(), out().string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.stderr_text, ::testing::HasSubstr("no-features"));
}

}  // namespace
}  // namespace sgalign::model
