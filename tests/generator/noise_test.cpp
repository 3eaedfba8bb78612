// The semantic-noise test sets (i)-(v) of the paper's Table 3 and the predicted-graph set: on
// a synthetic graph, and on the generated tiny benchmark compared with its ground truth.
#include "sgalign/generator/noise.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/core/predicates.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/io/rscan.h"
#include "sgalign/generator/subscenes.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign::generator {
namespace {

namespace fs = std::filesystem;
using sgalign::testing::TinyBenchmark;

// The documented count bounds: floor(p / 100 * n) for p in [15, 40].
std::size_t Lo(std::size_t n) { return static_cast<std::size_t>(15 / 100.0 * static_cast<double>(n)); }
std::size_t Hi(std::size_t n) { return static_cast<std::size_t>(40 / 100.0 * static_cast<double>(n)); }

SceneGraph SyntheticGraph(int objects, int relationships, std::uint64_t seed) {
  SceneGraph g;
  g.scene_id = "synthetic";
  Rng rng(seed);
  for (int i = 1; i <= objects; ++i) {
    SceneObject o;
    o.id = i;
    o.label = std::string(Info(Label::kChair).name);
    o.attributes["color"] = {"red"};
    o.points.xyz.emplace_back(static_cast<float>(i), 0.0F, 0.0F);
    g.objects.push_back(std::move(o));
  }
  std::set<std::tuple<int, int, int>> seen;
  while (static_cast<int>(g.relationships.size()) < relationships) {
    const int a = rng.UniformInt(1, objects);
    const int b = rng.UniformInt(1, objects);
    const int p = rng.UniformInt(1, kNumPredicates - 1);
    if (a == b || !seen.insert({a, b, p}).second) continue;
    g.relationships.push_back({a, b, p});
  }
  return g;
}

std::set<std::tuple<int, int, int>> EdgeSet(const SceneGraph& g) {
  std::set<std::tuple<int, int, int>> out;
  for (const Relationship& r : g.relationships) out.insert({r.subject_id, r.object_id, r.predicate});
  return out;
}

TEST(SemanticNoise, RemovesFifteenToFortyPercentOfRelationshipsOverTheWholeRange) {
  double lowest = 1, highest = 0;
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    const SceneGraph g = SyntheticGraph(50, 1000, seed);
    Rng rng(seed);
    const SceneGraph n = ApplySemanticNoise(g, NoiseScenario::kRelationshipsRemoved, NoiseParams{}, rng);
    const double removed = 1.0 - static_cast<double>(n.relationships.size()) / 1000.0;
    ASSERT_GE(removed, 0.15);
    ASSERT_LE(removed, 0.40);
    lowest = std::min(lowest, removed);
    highest = std::max(highest, removed);
    ASSERT_EQ(n.objects.size(), g.objects.size());
    const auto all = EdgeSet(g);
    for (const auto& e : EdgeSet(n)) ASSERT_TRUE(all.count(e));
  }
  EXPECT_LT(lowest, 0.17);
  EXPECT_GT(highest, 0.38);
}

TEST(SemanticNoise, RemovedObjectsTakeTheirRelationshipsWithThem) {
  const SceneGraph g = SyntheticGraph(100, 800, 3);
  Rng rng(4);
  const SceneGraph n = ApplySemanticNoise(g, NoiseScenario::kObjectsRemoved, NoiseParams{}, rng);
  EXPECT_GE(n.objects.size(), 60U);
  EXPECT_LE(n.objects.size(), 85U);
  std::set<std::int32_t> kept;
  for (const SceneObject& o : n.objects) kept.insert(o.id);
  std::vector<Relationship> expected;
  for (const Relationship& r : g.relationships) {
    if (kept.count(r.subject_id) && kept.count(r.object_id)) expected.push_back(r);
  }
  EXPECT_EQ(n.relationships, expected);
}

TEST(SemanticNoise, WrongPredicatesAreNeverNoneOrInside) {
  const int inside = *PredicateIndex("inside");
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const SceneGraph g = SyntheticGraph(40, 300, seed);
    Rng rng(seed + 100);
    const SceneGraph n = ApplySemanticNoise(g, NoiseScenario::kWrongLabelsAndRelationships, NoiseParams{}, rng);
    const auto all = EdgeSet(g);
    std::size_t changed = 0;
    for (const Relationship& r : n.relationships) {
      if (all.count({r.subject_id, r.object_id, r.predicate})) continue;
      ++changed;
      ASSERT_NE(r.predicate, 0);
      ASSERT_NE(r.predicate, inside);
    }
    ASSERT_GE(changed, 1U);
    ASSERT_LE(changed, Hi(300));
    std::size_t relabelled = 0;
    for (std::size_t i = 0; i < g.objects.size(); ++i) relabelled += g.objects[i].label != n.objects[i].label;
    ASSERT_GE(relabelled, Lo(40));
    ASSERT_LE(relabelled, Hi(40));
  }
}

TEST(SemanticNoise, WrongLabelsBringTheAttributeWordsOfTheNewLabel) {
  // Every object of the synthetic graph is a red chair: a relabelled one must be described as
  // what its new label says, an unchanged one keeps its words.
  std::size_t relabelled = 0, redescribed = 0;
  std::set<std::string> words;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const SceneGraph g = SyntheticGraph(40, 100, seed);
    Rng rng(seed + 7);
    const SceneGraph n = ApplySemanticNoise(g, NoiseScenario::kWrongLabels, NoiseParams{}, rng);
    ASSERT_EQ(n.objects.size(), g.objects.size());
    for (std::size_t i = 0; i < g.objects.size(); ++i) {
      if (n.objects[i].label == g.objects[i].label) {
        ASSERT_EQ(n.objects[i].attributes, g.objects[i].attributes);
        continue;
      }
      ++relabelled;
      redescribed += n.objects[i].attributes != g.objects[i].attributes;
      for (const auto& [kind, list] : n.objects[i].attributes)
        words.insert(list.begin(), list.end());
    }
  }
  ASSERT_GT(relabelled, 100U);
  EXPECT_GT(static_cast<double>(redescribed), 0.9 * static_cast<double>(relabelled));
  EXPECT_GT(words.size(), 20U) << "words of many classes, not one fixed replacement";
}

TEST(SemanticNoise, LabelsOnlyWrongLabelsKeepTheAttributeWords) {
  const SceneGraph g = SyntheticGraph(40, 100, 3);
  NoiseParams params;
  params.wrong_label_attributes = false;
  Rng rng(11);
  const SceneGraph n =
      ApplySemanticNoise(g, NoiseScenario::kWrongLabelsAndRelationships, params, rng);
  std::size_t relabelled = 0;
  for (std::size_t i = 0; i < g.objects.size(); ++i) {
    relabelled += n.objects[i].label != g.objects[i].label;
    EXPECT_EQ(n.objects[i].attributes, g.objects[i].attributes);
  }
  EXPECT_GE(relabelled, Lo(40));
}

// The validation and test splits of the tiny benchmark: ground truth and every noise set, by
// sub-scene id.
class GeneratedNoiseSets : public ::testing::Test {
 protected:
  static std::map<std::string, SceneGraph> Load(const fs::path& objects, const fs::path& relationships,
                                                const fs::path& clouds) {
    auto graphs = LoadRScanScenes(objects, relationships,
                                  [&](const std::string& id) { return clouds / id / "data.npy"; });
    EXPECT_TRUE(graphs.ok()) << graphs.status().ToString();
    std::map<std::string, SceneGraph> out;
    if (graphs.ok()) {
      for (SceneGraph& g : *graphs) {
        std::string id = g.scene_id;
        out.emplace(std::move(id), std::move(g));
      }
    }
    return out;
  }
  void SetUp() override {
    const TinyBenchmark& bench = TinyBenchmark::Get();
    ASSERT_TRUE(bench.ok());
    sub_ = bench.root() / "subscenes";
    // The noise and predicted sets cover the validation and the test split.
    gt_ = Load(sub_ / "objects_test.json", sub_ / "relationships_test.json", sub_ / "scenes");
    auto val = Load(sub_ / "objects_val.json", sub_ / "relationships_val.json", sub_ / "scenes");
    ASSERT_FALSE(gt_.empty());
    ASSERT_FALSE(val.empty());
    gt_.merge(val);
  }
  std::map<std::string, SceneGraph> Noise(const char* set) const {
    return Load(sub_ / "noise" / set / "objects.json", sub_ / "noise" / set / "relationships.json", sub_ / "scenes");
  }
  fs::path sub_;
  std::map<std::string, SceneGraph> gt_;
};

TEST_F(GeneratedNoiseSets, RelationshipsRemovedSetDropsFifteenToFortyPercentOfEdges) {
  const auto noise = Noise("rel_removed");
  ASSERT_EQ(noise.size(), gt_.size());
  double removed = 0, total = 0;
  for (const auto& [id, g] : gt_) {
    const SceneGraph& n = noise.at(id);
    ASSERT_EQ(n.objects.size(), g.objects.size()) << id;
    const auto all = EdgeSet(g);
    for (const auto& e : EdgeSet(n)) EXPECT_TRUE(all.count(e)) << id;
    const std::size_t gone = g.relationships.size() - n.relationships.size();
    EXPECT_GE(gone, Lo(g.relationships.size())) << id;
    EXPECT_LE(gone, Hi(g.relationships.size())) << id;
    removed += static_cast<double>(gone);
    total += static_cast<double>(g.relationships.size());
  }
  ASSERT_GT(total, 0);
  EXPECT_GE(removed / total, 0.15);
  EXPECT_LE(removed / total, 0.40);
}

TEST_F(GeneratedNoiseSets, ObjectsRemovedSetDropsObjectsWithTheirEdges) {
  const auto noise = Noise("obj_removed");
  ASSERT_EQ(noise.size(), gt_.size());
  for (const auto& [id, g] : gt_) {
    const SceneGraph& n = noise.at(id);
    const std::size_t gone = g.objects.size() - n.objects.size();
    EXPECT_GE(gone, Lo(g.objects.size())) << id;
    EXPECT_LE(gone, Hi(g.objects.size())) << id;
    std::set<std::int32_t> kept;
    for (const SceneObject& o : n.objects) {
      const SceneObject* truth = g.FindObject(o.id);
      ASSERT_NE(truth, nullptr) << id;
      EXPECT_EQ(o.label, truth->label);
      EXPECT_EQ(o.attributes, truth->attributes);
      EXPECT_EQ(o.points.size(), truth->points.size());
      kept.insert(o.id);
    }
    std::vector<Relationship> expected;
    for (const Relationship& r : g.relationships) {
      if (kept.count(r.subject_id) && kept.count(r.object_id)) expected.push_back(r);
    }
    EXPECT_EQ(n.relationships, expected) << id;
    // The removed objects' points stay in the cloud, unlabelled by the graph.
    EXPECT_EQ(n.scan_cloud->points.size(), g.scan_cloud->points.size());
  }
}

TEST_F(GeneratedNoiseSets, RelationshipsAndObjectsRemovedSetDoesBoth) {
  const auto noise = Noise("rel_obj_removed");
  ASSERT_EQ(noise.size(), gt_.size());
  for (const auto& [id, g] : gt_) {
    const SceneGraph& n = noise.at(id);
    const std::size_t gone = g.objects.size() - n.objects.size();
    EXPECT_GE(gone, Lo(g.objects.size())) << id;
    EXPECT_LE(gone, Hi(g.objects.size())) << id;
    std::set<std::int32_t> kept;
    for (const SceneObject& o : n.objects) kept.insert(o.id);
    std::set<std::tuple<int, int, int>> restricted;
    for (const Relationship& r : g.relationships) {
      if (kept.count(r.subject_id) && kept.count(r.object_id)) restricted.insert({r.subject_id, r.object_id, r.predicate});
    }
    for (const auto& e : EdgeSet(n)) EXPECT_TRUE(restricted.count(e)) << id;
    const std::size_t dropped = restricted.size() - n.relationships.size();
    EXPECT_GE(dropped, Lo(restricted.size())) << id;
    EXPECT_LE(dropped, Hi(restricted.size())) << id;
  }
}

TEST_F(GeneratedNoiseSets, WrongLabelSetsRelabelFifteenToFortyPercentOfObjects) {
  for (const char* set : {"wrong_labels", "wrong_labels_rels"}) {
    const auto noise = Noise(set);
    ASSERT_EQ(noise.size(), gt_.size()) << set;
    double changed_edges = 0, edges = 0;
    std::size_t relabelled_total = 0, redescribed = 0;
    for (const auto& [id, g] : gt_) {
      const SceneGraph& n = noise.at(id);
      ASSERT_EQ(n.objects.size(), g.objects.size()) << set << " " << id;
      std::size_t relabelled = 0;
      for (const SceneObject& o : n.objects) {
        const SceneObject* truth = g.FindObject(o.id);
        ASSERT_NE(truth, nullptr);
        if (o.label == truth->label) {
          EXPECT_EQ(o.attributes, truth->attributes) << set << " " << id << " object " << o.id;
          continue;
        }
        ++relabelled;
        redescribed += o.attributes != truth->attributes;
        ASSERT_TRUE(LabelFromName(o.label).has_value()) << o.label << " is a catalogue label";
        EXPECT_EQ(o.global_id, Info(*LabelFromName(o.label)).global_id) << "class ids follow the new label";
      }
      EXPECT_GE(relabelled, Lo(g.objects.size())) << set << " " << id;
      EXPECT_LE(relabelled, Hi(g.objects.size())) << set << " " << id;
      relabelled_total += relabelled;
      if (std::string(set) == "wrong_labels") {
        EXPECT_EQ(n.relationships, g.relationships) << id;
        continue;
      }
      // (v): some predicates replaced; subject and object unchanged.
      std::set<std::pair<int, int>> ends;
      for (const Relationship& r : g.relationships) ends.insert({r.subject_id, r.object_id});
      const auto all = EdgeSet(g);
      std::size_t changed = 0;
      for (const Relationship& r : n.relationships) {
        EXPECT_TRUE(ends.count({r.subject_id, r.object_id})) << id;
        changed += all.count({r.subject_id, r.object_id, r.predicate}) == 0;
      }
      EXPECT_LE(changed, Hi(g.relationships.size())) << id;
      changed_edges += static_cast<double>(changed);
      edges += static_cast<double>(g.relationships.size());
    }
    ASSERT_GT(relabelled_total, 0U) << set;
    EXPECT_GT(static_cast<double>(redescribed), 0.8 * static_cast<double>(relabelled_total))
        << set << ": the attribute words follow the wrong label";
    if (std::string(set) == "wrong_labels_rels") {
      ASSERT_GT(edges, 0);
      EXPECT_GT(changed_edges / edges, 0.10) << "wrong relationships in (v)";
    }
  }
}

TEST_F(GeneratedNoiseSets, PredictedGraphsConfuseLabelsSegmentAndMissOrInventEdges) {
  const auto predicted = Load(sub_ / "predicted" / "objects.json", sub_ / "predicted" / "relationships.json",
                              sub_ / "predicted" / "scenes");
  ASSERT_EQ(predicted.size(), gt_.size());
  int confused = 0, new_instances = 0, vanished = 0, spurious = 0;
  double missed = 0, kept_candidates = 0;
  for (const auto& [id, g] : gt_) {
    const SceneGraph& p = predicted.at(id);
    EXPECT_EQ(p.scan_cloud->points.size(), g.scan_cloud->points.size()) << "same points, predicted instances";
    std::int32_t max_gt_id = 0;
    for (const SceneObject& o : g.objects) max_gt_id = std::max(max_gt_id, o.id);
    for (const SceneObject& o : p.objects) {
      const SceneObject* truth = g.FindObject(o.id);
      if (truth == nullptr) {
        EXPECT_GT(o.id, max_gt_id) << "a split part gets a new id";
        ++new_instances;
        continue;
      }
      if (o.label != truth->label) {
        ++confused;
        const auto from = LabelFromName(truth->label);
        const auto to = LabelFromName(o.label);
        ASSERT_TRUE(from && to);
        const auto similar = SimilarLabels(*from);
        EXPECT_NE(std::find(similar.begin(), similar.end(), *to), similar.end())
            << truth->label << " confused with a dissimilar " << o.label;
      }
    }
    for (const SceneObject& o : g.objects) {
      if (o.points.size() >= 50 && p.FindObject(o.id) == nullptr) ++vanished;  // merged into its support
    }
    const auto truth_edges = EdgeSet(g);
    for (const auto& e : EdgeSet(p)) spurious += truth_edges.count(e) == 0;
    const auto predicted_edges = EdgeSet(p);
    for (const Relationship& r : g.relationships) {
      const SceneObject* s = p.FindObject(r.subject_id);
      const SceneObject* o = p.FindObject(r.object_id);
      if (s == nullptr || o == nullptr || s->points.size() < 50 || o->points.size() < 50) continue;
      kept_candidates += 1;
      missed += predicted_edges.count({r.subject_id, r.object_id, r.predicate}) == 0;
    }
  }
  EXPECT_GT(confused, 0);
  EXPECT_GT(new_instances, 0) << "over-segmentation";
  EXPECT_GT(vanished, 0) << "under-segmentation";
  EXPECT_GT(spurious, 0);
  ASSERT_GT(kept_candidates, 0);
  EXPECT_GT(missed / kept_candidates, 0.15);
  EXPECT_LT(missed / kept_candidates, 0.6);
  // Anchors of the predicted pairs are predicted instances present in both graphs.
  std::vector<SubscenePair> all_pairs;
  for (const char* split : {"val", "test"}) {
    auto pairs = ReadPairFile(sub_ / "predicted" / (std::string("anchors_") + split + ".json"));
    ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
    EXPECT_FALSE(pairs->empty()) << split;
    all_pairs.insert(all_pairs.end(), pairs->begin(), pairs->end());
  }
  for (const SubscenePair& pair : all_pairs) {
    const SceneGraph& a = predicted.at(pair.src_id);
    const SceneGraph& b = predicted.at(pair.ref_id);
    std::vector<std::int32_t> both;
    const auto pa = PresentObjects(a, 50);
    const auto pb = PresentObjects(b, 50);
    std::set_intersection(pa.begin(), pa.end(), pb.begin(), pb.end(), std::back_inserter(both));
    std::vector<std::int32_t> anchors = pair.anchor_ids;
    std::sort(anchors.begin(), anchors.end());
    EXPECT_EQ(anchors, both);
  }
}

}  // namespace
}  // namespace sgalign::generator
