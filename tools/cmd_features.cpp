// `sgalign features`: the model inputs of a benchmark split, exported for training
// (format: docs/training.md), or the attribute vocabulary built from a split.
//
//   sgalign features DATASET --split train|val|test [--set gt|...] [--moved] [--frame
//   world|invariant] [--vocab FILE]
//                    [--points 512] [--edges relationships|complete] [--out FEATDIR] ...
//   sgalign features --build-vocab DATASET --split train [--flat] --out
//   data/vocab/attributes-v1.txt
//
// The work is in the library (sgalign/preprocess/feature_export.h, attribute_vocabulary.h);
// this file maps the benchmark reader's split onto it and prints a summary.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/feature_export.h"
#include "tools/commands.h"
#include "tools/model_options.h"

#if __has_include("sgalign/dataset/benchmark_dataset.h")
#include "sgalign/dataset/benchmark_dataset.h"
#define SGALIGN_HAVE_BENCHMARK_READER 1
#endif

namespace sgalign::cli {
namespace {

struct FeaturesCommandOptions {
  std::string dataset;
  std::string split = "train";
  std::string set = "gt";
  bool moved = false;
  std::string vocab;  // default: the shipped vocabulary (model_options.h)
  int points = kDefaultSampledPoints;
  std::string edges = "complete";
  std::string histogram = "outgoing";
  bool reference_none = false;
  std::uint64_t seed = 0;
  std::string frame = "world";
  int threads = 0;
  std::string out;
  bool build_vocab = false;
  bool flat = false;
  bool graph_only = false;
};

int Fail(const Status& status) {
  fmt::print(stderr, "features: {}\n", status.ToString());
  return 1;
}

#ifdef SGALIGN_HAVE_BENCHMARK_READER
int RunFeatures(const FeaturesCommandOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto graph_set = GraphSetFromName(o.set);
  if (!graph_set.ok()) {
    fmt::print(stderr, "features: --set: {}\n", graph_set.status().message());
    return 2;
  }
  if (o.graph_only && o.frame != "invariant") {
    fmt::print(stderr, "features: --graph-only needs --frame invariant (variant sgalign-graph)\n");
    return 2;
  }
  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;  // features need the objects' points only
  auto split = LoadBenchmarkSplit(o.dataset, o.split, *graph_set, load);
  if (!split.ok()) return Fail(split.status());
  std::vector<SceneGraph>& scenes = split->subscenes;

  if (o.build_vocab) {
    auto vocab = AttributeVocabulary::Build(
        scenes, o.flat ? VocabularyMode::kFlat : VocabularyMode::kKindQualified);
    if (!vocab.ok()) return Fail(vocab.status());
    const Status saved = vocab->Save(o.out);
    if (!saved.ok()) return Fail(saved);
    fmt::print("vocabulary {}: {} terms ({}) from {} sub-scenes of {} split {}\n", o.out,
               vocab->size(), o.flat ? "flat" : "kind:word", scenes.size(), o.dataset, o.split);
    return 0;
  }

  if (o.moved) {
    for (SceneGraph& g : scenes) {
      const auto t = split->moved_transforms.find(g.scene_id);
      if (t != split->moved_transforms.end()) g = TransformedSceneGraph(g, t->second);
    }
  }
  auto vocab = AttributeVocabulary::Load(o.vocab);
  if (!vocab.ok()) {
    return Fail(vocab.status().WithContext("attribute vocabulary (--vocab)"));
  }
  std::vector<ScenePairSpec> pairs;
  pairs.reserve(split->pairs.size());
  for (const auto& p : split->pairs) pairs.push_back({p.src_id, p.ref_id, p.overlap, p.anchor_ids});

  FeatureSetBuildOptions build;
  build.features.num_points = o.points;
  build.features.structure_edges = *ParseStructureEdges(o.edges);
  build.features.histogram.direction = *ParseHistogramDirection(o.histogram);
  build.features.histogram.count_unrelated_as_none = o.reference_none;
  build.features.seed = o.seed;
  build.features.frame = *ParseFeatureFrame(o.frame);
  build.features.graph_only = o.graph_only;
  build.threads = o.threads > 0
                      ? o.threads
                      : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  FeatureSetReport report;
  auto set = BuildFeatureSet(scenes, pairs, *vocab, build, &report);
  if (!set.ok()) return Fail(set.status());
  const Status written = WriteFeatureSet(o.out, *set);
  if (!written.ok()) return Fail(written);

  std::size_t objects = 0;
  for (const auto& f : set->scenes) objects += f.object_ids.size();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("features {}: {} scenes, {} objects, {} pairs ({} split {}, set {}{}) in {:.1f} s\n",
             o.out, set->scenes.size(), objects, set->pairs.size(), o.dataset, o.split, o.set,
             o.moved ? ", moved" : "", seconds);
  fmt::print("  vocabulary {}; {} unknown attribute words ignored\n", set->vocabulary,
             report.unknown_attribute_words);
  fmt::print(
      "  dropped: {} objects (< {} points), {} scenes (< {} objects), {} pairs, {} anchors;"
      " {} pairs without anchors\n",
      report.dropped_objects, build.features.min_object_points, report.skipped_scenes.size(),
      build.features.min_objects, report.skipped_pairs, report.dropped_anchors,
      report.pairs_without_anchors);
  return 0;
}
#else
int RunFeatures(const FeaturesCommandOptions&) {
  fmt::print(stderr, "features: this build has no benchmark reader (sgalign/dataset)\n");
  return 1;
}
#endif

}  // namespace

void AddFeaturesCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<FeaturesCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "features",
      "Export the model's input features of a benchmark split (for training), or "
      "build the attribute vocabulary (--build-vocab)");
  cmd->add_option("dataset", o->dataset, "benchmark folder (sgalign generate, or real 3RScan)")
      ->required();
  cmd->add_option("--split", o->split, "train, val or test")
      ->check(CLI::IsMember({"train", "val", "test"}));
  cmd->add_option("--set", o->set,
                  "scene graphs: gt, rel_removed, obj_removed, rel_obj_removed, wrong_labels, "
                  "wrong_labels_rels, predicted (noise sets and predicted: test split)");
  cmd->add_flag("--moved", o->moved, "each sub-scene in its own random frame (the moved setting)");
  AddModelOptions(cmd, nullptr, &o->vocab, [o] { return !o->build_vocab; });
  cmd->add_option("--points", o->points, "farthest-point samples per object")
      ->check(CLI::Range(1, 65536));
  cmd->add_option("--edges", o->edges, "structure graph edges: relationships or complete")
      ->check(CLI::IsMember({"relationships", "complete"}));
  cmd->add_option("--histogram", o->histogram, "relationship histogram: outgoing, incoming, both")
      ->check(CLI::IsMember({"outgoing", "incoming", "both"}));
  cmd->add_flag("--reference-none", o->reference_none,
                "count unrelated object pairs at 'none' as the reference implementation does");
  cmd->add_option("--seed", o->seed, "sampling seed");
  cmd->add_option("--frame", o->frame,
                  "model inputs: world (the paper's, variant sgaligner) or invariant (sgalign-inv)")
      ->check(CLI::IsMember({"world", "invariant"}));
  cmd->add_flag("--graph-only", o->graph_only,
                "objects placed by their positions, no point samples (graph_features.h): the "
                "input of the graph-only model (variant sgalign-graph; needs --frame invariant)");
  cmd->add_option("--threads", o->threads, "worker threads (0: all cores)")
      ->check(CLI::Range(0, 256));
  cmd->add_option("--out", o->out,
                  "output: feature directory, or vocabulary file with --build-vocab")
      ->required();
  cmd->add_flag("--build-vocab", o->build_vocab,
                "build the attribute vocabulary of the split's scene graphs into --out");
  cmd->add_flag("--flat", o->flat, "with --build-vocab: one term per word, whatever its kind");
  cmd->callback([o, exit_code] { *exit_code = RunFeatures(*o); });
}

}  // namespace sgalign::cli
