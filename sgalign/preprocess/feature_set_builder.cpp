#include <algorithm>
#include <atomic>
#include <optional>
#include <thread>
#include <unordered_map>

#include "sgalign/preprocess/feature_export.h"

namespace sgalign {
namespace {

struct SceneOutcome {
  std::optional<SceneFeatures> features;
  Status status;
  FeatureReport report;
};

std::vector<SceneOutcome> BuildAllScenes(std::span<const SceneGraph> scenes,
                                         const AttributeVocabulary& vocab,
                                         const FeatureSetBuildOptions& options) {
  std::vector<SceneOutcome> outcomes(scenes.size());
  std::atomic<std::size_t> next{0};
  auto work = [&]() {
    for (std::size_t i = next++; i < scenes.size(); i = next++) {
      auto f = BuildSceneFeatures(scenes[i], vocab, options.features, &outcomes[i].report);
      if (f.ok()) {
        outcomes[i].features = std::move(f).value();
      } else {
        outcomes[i].status = f.status();
      }
    }
  };
  const auto threads = static_cast<std::size_t>(std::clamp(options.threads, 1, 256));
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < std::min(threads, scenes.size()); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return outcomes;
}

}  // namespace

StatusOr<FeatureSet> BuildFeatureSet(std::span<const SceneGraph> scenes,
                                     std::span<const ScenePairSpec> pairs,
                                     const AttributeVocabulary& vocab,
                                     const FeatureSetBuildOptions& options,
                                     FeatureSetReport* report) {
  SGALIGN_RETURN_IF_ERROR(ValidateFeatureOptions(options.features));
  std::unordered_map<std::string, std::size_t> scene_index;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    if (!scene_index.emplace(scenes[i].scene_id, i).second) {
      return InvalidArgument("feature set: duplicate scene id '{}'", scenes[i].scene_id);
    }
  }
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    for (const std::string* id : {&pairs[p].src_id, &pairs[p].ref_id}) {
      if (!scene_index.contains(*id)) {
        return InvalidArgument("feature set: pair {} names scene '{}', which is not in the set", p,
                               *id);
      }
    }
  }

  std::vector<SceneOutcome> outcomes = BuildAllScenes(scenes, vocab, options);

  FeatureSetReport rep;
  FeatureSet set;
  set.num_points =
      options.features.graph_only ? 1 : options.features.num_points;  // graph: one each
  set.vocabulary = vocab.Identity();
  set.vocab_size = vocab.size();
  for (const AttributeTerm& t : vocab.terms()) set.vocabulary_terms.push_back(t.ToString());
  set.options = options.features;
  std::vector<int> new_index(scenes.size(), -1);
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    SceneOutcome& o = outcomes[i];
    if (!o.features) {
      if (o.status.code() == StatusCode::kFailedPrecondition) {
        rep.skipped_scenes.push_back(scenes[i].scene_id);
        continue;
      }
      return o.status;
    }
    rep.dropped_objects += o.report.dropped_object_ids.size();
    rep.unknown_attribute_words += static_cast<std::size_t>(o.report.unknown_attribute_words);
    new_index[i] = static_cast<int>(set.scenes.size());
    set.scenes.push_back(std::move(*o.features));
  }

  auto rows_of = [](const SceneFeatures& f) {
    std::unordered_map<std::int32_t, int> rows;
    for (int r = 0; r < f.num_objects(); ++r)
      rows.emplace(f.object_ids[static_cast<std::size_t>(r)], r);
    return rows;
  };
  for (const ScenePairSpec& spec : pairs) {
    const int src = new_index[scene_index.at(spec.src_id)];
    const int ref = new_index[scene_index.at(spec.ref_id)];
    if (src < 0 || ref < 0) {
      ++rep.skipped_pairs;
      continue;
    }
    const auto src_rows = rows_of(set.scenes[static_cast<std::size_t>(src)]);
    const auto ref_rows = rows_of(set.scenes[static_cast<std::size_t>(ref)]);
    FeaturePair pair{src, ref, spec.overlap, {}};
    for (const std::int32_t id : spec.anchor_ids) {
      const auto s = src_rows.find(id);
      const auto r = ref_rows.find(id);
      if (s == src_rows.end() || r == ref_rows.end()) {
        ++rep.dropped_anchors;
        continue;
      }
      pair.anchors.push_back({s->second, r->second});
    }
    if (pair.anchors.empty()) ++rep.pairs_without_anchors;
    set.pairs.push_back(std::move(pair));
  }
  if (report != nullptr) *report = std::move(rep);
  return set;
}

}  // namespace sgalign
