// Localisation in a prior map (localization.h) and the map of a finished mosaic (mosaic_map.h),
// on a constructed room: a cut of it localised in the whole room, and in the fused map of two
// overlapping cuts placed by known poses. The model is randomly initialised; every object gets
// an attribute word of its own, so the attribute modality alone identifies it (as in
// alignment_pipeline_test's verified cases) and the geometry decides the rest.
#include "sgalign/pipeline/localization.h"

#include <filesystem>
#include <set>
#include <tuple>

#include <gtest/gtest.h>
#include <unistd.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/mosaic_map.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

constexpr int kWords = 64;

void NameObjects(SceneGraph* g) {
  for (SceneObject& o : g->objects) o.attributes["color"] = {"c" + std::to_string(o.id % kWords)};
}

class LocalizationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-localization-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    std::vector<AttributeTerm> terms;
    for (int w = 0; w < kWords; ++w) terms.push_back({"color", "c" + std::to_string(w)});
    auto vocab = AttributeVocabulary::FromTerms(terms);
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 9;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());

    SyntheticRoomConfig room_config;
    room_config.furniture = 24;
    width_ = room_config.width;
    room_ = new SceneGraph(MakeSyntheticRoom(room_config));
    room_config.sampling_seed = 77;  // a second capture of the same room
    resampled_ = new SceneGraph(MakeSyntheticRoom(room_config));
    PipelineConfig c;
    c.model_path = (*dir_ / "model.safetensors").string();
    c.vocabulary_path = (*dir_ / "attributes.txt").string();
    auto p = CreateAlignmentPipeline(c);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    pipeline_ = std::move(p).value().release();
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete room_;
    delete resampled_;
    delete pipeline_;
  }

  // A cut [0, max_x) of one capture against the cut [min_x, 1) of the other, each moved.
  static SyntheticPair Cut(float max_x, float min_x, std::uint64_t seed) {
    SyntheticPairConfig config;
    config.source_max_x = max_x;
    config.reference_min_x = min_x;
    config.seed = seed;
    SyntheticPair pair = MakeSyntheticPair(*resampled_, *room_, width_, config);
    NameObjects(&pair.source);
    NameObjects(&pair.reference);
    return pair;
  }

  static LocalizeOptions Options() {
    LocalizeOptions o;
    o.registration.align.modalities = "A";
    return o;
  }

  static fs::path* dir_;
  static float width_;
  static SceneGraph* room_;
  static SceneGraph* resampled_;
  static AlignmentPipeline* pipeline_;
};

fs::path* LocalizationTest::dir_ = nullptr;
float LocalizationTest::width_ = 0.F;
SceneGraph* LocalizationTest::room_ = nullptr;
SceneGraph* LocalizationTest::resampled_ = nullptr;
AlignmentPipeline* LocalizationTest::pipeline_ = nullptr;

TEST_F(LocalizationTest, ALocalScanGetsItsPoseInTheWholeRoomAndTrueMatches) {
  const SyntheticPair pair = Cut(0.4F, 0.F, 4);  // the reference is the whole room
  ASSERT_GT(pair.reference.objects.size(), pair.source.objects.size() + 5);
  auto r = Localize(*pipeline_, pair.source, pair.reference, Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->localized) << r->registration.failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->pose, pair.gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->pose, pair.gt), 5.0);
  EXPECT_TRUE(r->alignment.verified);
  EXPECT_EQ(r->map_objects, static_cast<int>(pair.reference.objects.size()));
  EXPECT_EQ(r->scan_objects, static_cast<int>(r->alignment.matches.size()));
  EXPECT_EQ(r->alignment.matches.front().candidates.size(), 2U);  // the registration's K
  LocalizeOptions ranked = Options();
  ranked.top_k = 5;
  auto five = Localize(*pipeline_, pair.source, pair.reference, ranked);
  ASSERT_TRUE(five.ok());
  EXPECT_EQ(five->alignment.matches.front().candidates.size(), 5U);
  EXPECT_EQ(five->registration.matches_used.size(), r->registration.matches_used.size());
  int correct = 0;
  for (const NodeMatch& m : r->alignment.matches) {
    ASSERT_FALSE(m.candidates.empty());
    correct += m.candidates[0].ref_id == m.src_id ? 1 : 0;
  }
  EXPECT_GE(correct, r->scan_objects * 8 / 10);
  // The map objects the scan does not see leave the scan's coverage high; the paper's xi,
  // normalised by the map's objects, cannot reach it.
  EXPECT_GT(r->scan_coverage, 0.7F);
  EXPECT_LT(r->alignment.alignment_score, r->scan_coverage);
  EXPECT_GE(r->alignment.unmatched_reference.size(),
            pair.reference.objects.size() - pair.source.objects.size());
}

TEST_F(LocalizationTest, BadOptionsAreInvalidArgument) {
  const SyntheticPair pair = Cut(0.4F, 0.F, 4);
  LocalizeOptions o = Options();
  o.registration.min_fitness = 2.F;
  EXPECT_EQ(Localize(*pipeline_, pair.source, pair.reference, o).status().code(),
            StatusCode::kInvalidArgument);
  o = Options();
  o.registration.align.top_k = 0;
  EXPECT_EQ(Localize(*pipeline_, pair.source, pair.reference, o).status().code(),
            StatusCode::kInvalidArgument);
  o = Options();
  o.top_k = -1;
  EXPECT_EQ(Localize(*pipeline_, pair.source, pair.reference, o).status().code(),
            StatusCode::kInvalidArgument);
}

// Two overlapping cuts A = [0, 0.6), B = [0.35, 1) of the room, A registered onto B (the mosaic's
// one edge, with the true matches of the objects both see) and placed by the true poses, B the
// origin.
struct TwoSceneMosaic {
  SyntheticPair pair;
  std::vector<std::optional<Eigen::Matrix4f>> poses;
  std::vector<MosaicEdge> edges;
};

TwoSceneMosaic MakeMosaic(const SyntheticPair& pair) {
  TwoSceneMosaic m{pair, {pair.gt, Eigen::Matrix4f::Identity()}, {}};
  MosaicEdge e;
  e.src_index = 0;
  e.ref_index = 1;
  e.registration.success = true;
  e.registration.transform = pair.gt;
  for (const auto& [src, ref] : pair.anchors) {
    e.registration.matches_used.push_back({src, {{ref, 0.9F, true}}, false});
  }
  m.edges.push_back(std::move(e));
  return m;
}

// Relationships between objects of consecutive ids ("close by", predicate 6), in both scenes.
void RelateNeighbours(SceneGraph* g) {
  for (const SceneObject& a : g->objects) {
    if (g->FindObject(a.id + 1) != nullptr) g->relationships.push_back({a.id, a.id + 1, 6});
  }
}

TEST_F(LocalizationTest, MosaicMapFusesTheObjectsItsEdgesMatchedAndRenamesTheRest) {
  TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  RelateNeighbours(&m.pair.source);
  RelateNeighbours(&m.pair.reference);
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  auto built = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  const std::size_t a = m.pair.source.objects.size();
  const std::size_t b = m.pair.reference.objects.size();
  const std::size_t shared = m.pair.anchors.size();
  ASSERT_GT(shared, 3U);
  EXPECT_EQ(built->map.objects.size(), a + b - shared);
  EXPECT_EQ(built->fused_objects, static_cast<int>(shared));
  EXPECT_EQ(built->placed_scenes, 2);
  ASSERT_EQ(built->sources.size(), built->map.objects.size());
  std::set<std::int32_t> ids;
  for (std::size_t i = 0; i < built->map.objects.size(); ++i) {
    const SceneObject& o = built->map.objects[i];
    EXPECT_EQ(o.id, static_cast<std::int32_t>(i + 1));
    ids.insert(o.id);
    const auto& src = built->sources[i];
    ASSERT_FALSE(src.empty());
    if (src.size() == 2) {  // a fused object: the same object in both scenes, in B's frame
      EXPECT_EQ(src[0].scene_index, 0);
      EXPECT_EQ(src[1].scene_index, 1);
      EXPECT_EQ(src[0].object_id, src[1].object_id);
      const SceneObject* in_b = m.pair.reference.FindObject(src[1].object_id);
      ASSERT_NE(in_b, nullptr);
      // In B's frame: the fused points cover B's own view of the object (and A's, moved).
      Eigen::Vector3f lo = o.points.xyz.front(), hi = lo;
      for (const Eigen::Vector3f& p : o.points.xyz) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const Eigen::Vector3f c = *ObjectPosition(*in_b);
      EXPECT_TRUE((c.array() >= lo.array() - 0.05F).all() &&
                  (c.array() <= hi.array() + 0.05F).all());
      EXPECT_GE(o.points.size(), 1U);
    }
  }
  // Every relationship once: those both scenes have between shared objects are not doubled.
  std::set<std::tuple<std::int32_t, std::int32_t, std::int32_t>> edges;
  for (const Relationship& r : built->map.relationships) {
    EXPECT_TRUE(ids.contains(r.subject_id));
    EXPECT_TRUE(ids.contains(r.object_id));
    EXPECT_NE(r.subject_id, r.object_id);
    EXPECT_TRUE(edges.insert({r.subject_id, r.object_id, r.predicate}).second);
  }
  std::set<std::int32_t> both;
  for (const auto& [src, ref] : m.pair.anchors) both.insert(src);
  std::size_t doubled = 0;
  for (const Relationship& r : m.pair.source.relationships) {
    doubled += both.contains(r.subject_id) && both.contains(r.object_id) ? 1 : 0;
  }
  EXPECT_EQ(built->map.relationships.size(),
            m.pair.source.relationships.size() + m.pair.reference.relationships.size() - doubled);
}

TEST_F(LocalizationTest, MosaicMapKeepsApartMatchesThatTheirPosesContradict) {
  TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  // A wrong pose for A, 5 m up: no matched pair of objects meets any more.
  Eigen::Matrix4f shifted = m.pair.gt;
  shifted(2, 3) += 5.F;
  m.poses[0] = shifted;
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  auto built = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  EXPECT_EQ(built->fused_objects, 0);
  EXPECT_EQ(built->map.objects.size(),
            m.pair.source.objects.size() + m.pair.reference.objects.size());
  // An unplaced scene contributes nothing.
  m.poses[0].reset();
  built = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(built.ok());
  EXPECT_EQ(built->map.objects.size(), m.pair.reference.objects.size());
}

TEST_F(LocalizationTest, MosaicMapFusesOnlyMatchesOfOneLabelThatShareSurface) {
  TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  auto all = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(all.ok());
  // Another label on one side of the first match: that pair stays two map objects.
  SceneObject* relabelled = m.pair.reference.FindObject(m.pair.anchors[0].second);
  ASSERT_NE(relabelled, nullptr);
  relabelled->label += "-other";
  auto by_label = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(by_label.ok());
  EXPECT_EQ(by_label->fused_objects, all->fused_objects - 1);
  MosaicMapConfig any_label;
  any_label.same_label = false;
  auto ignored = BuildMosaicMap(scenes, m.poses, m.edges, any_label);
  ASSERT_TRUE(ignored.ok());
  EXPECT_EQ(ignored->fused_objects, all->fused_objects);
  // A's pose 1 m too high: the grown boxes of its walls still meet B's, but the walls share only
  // part of their surface (and floors and furniture none), below a strict share of 0.9.
  m.poses[0]->col(3).head<3>() += Eigen::Vector3f(0.F, 0.F, 1.F);
  MosaicMapConfig strict;
  strict.min_shared = 0.9F;
  auto apart = BuildMosaicMap(scenes, m.poses, m.edges, strict);
  ASSERT_TRUE(apart.ok());
  EXPECT_LT(apart->fused_objects, by_label->fused_objects);
}

TEST_F(LocalizationTest, MosaicMapNeverFusesTwoObjectsOfOneScene) {
  TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  ASSERT_GE(m.pair.anchors.size(), 2U);
  // A second candidate per match: A's first anchor also "matches" B's second anchor. If both
  // were taken, B's two objects would become one map object.
  const auto [a0, b0] = m.pair.anchors[0];
  const auto [a1, b1] = m.pair.anchors[1];
  (void)a1;
  m.edges[0].registration.matches_used[0].candidates.push_back({b1, 0.95F, true});
  MosaicMapConfig config;
  config.fuse_distance = 100.F;  // the distance gate off
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  auto built = BuildMosaicMap(scenes, m.poses, m.edges, config);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  for (const auto& sources : built->sources) {
    std::set<int> scenes_seen;
    for (const MapObjectSource& s : sources) EXPECT_TRUE(scenes_seen.insert(s.scene_index).second);
  }
  (void)a0;
  (void)b0;
}

TEST_F(LocalizationTest, MosaicMapRejectsBadInput) {
  const TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  std::vector<std::optional<Eigen::Matrix4f>> one = {m.poses[0]};
  EXPECT_EQ(BuildMosaicMap(scenes, one, m.edges).status().code(), StatusCode::kInvalidArgument);
  std::vector<std::optional<Eigen::Matrix4f>> none(2);
  EXPECT_EQ(BuildMosaicMap(scenes, none, m.edges).status().code(), StatusCode::kFailedPrecondition);
  std::vector<MosaicEdge> bad = m.edges;
  bad[0].ref_index = 7;
  auto r = BuildMosaicMap(scenes, m.poses, bad);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("edge"), std::string::npos);
  MosaicMapConfig config;
  config.fuse_distance = 0.F;
  EXPECT_EQ(BuildMosaicMap(scenes, m.poses, m.edges, config).status().code(),
            StatusCode::kInvalidArgument);
  const SceneGraph* with_null[] = {&m.pair.source, nullptr};
  EXPECT_EQ(BuildMosaicMap(with_null, m.poses, m.edges).status().code(),
            StatusCode::kInvalidArgument);
}

TEST_F(LocalizationTest, AScanIsLocalisedInTheFusedMapOfAMosaic) {
  const TwoSceneMosaic m = MakeMosaic(Cut(0.6F, 0.35F, 5));
  const SceneGraph* scenes[] = {&m.pair.source, &m.pair.reference};
  auto built = BuildMosaicMap(scenes, m.poses, m.edges);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  // The scan: a cut of the other capture, moved; its truth in B's frame is gt of a pair whose
  // reference is the whole room cut the same way as B ([0.35, 1) of the room), so scan objects
  // left of that cut are found through A's part of the map.
  const SyntheticPair scan = Cut(0.5F, 0.35F, 5);
  auto r = Localize(*pipeline_, scan.source, built->map, Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->localized) << r->registration.failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->pose, scan.gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->pose, scan.gt), 5.0);
  // The map's ids are its own: a match names a map object standing for the same scene object.
  int correct = 0;
  for (const AssignedMatch& a : r->alignment.assignment) {
    const auto& sources = built->sources[static_cast<std::size_t>(a.ref_id - 1)];
    correct += sources.front().object_id == a.src_id ? 1 : 0;
  }
  EXPECT_GE(correct, static_cast<int>(r->alignment.assignment.size()) * 8 / 10);
}

}  // namespace
}  // namespace sgalign
