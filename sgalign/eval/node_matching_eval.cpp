#include "sgalign/eval/node_matching_eval.h"

#include <algorithm>
#include <atomic>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/pipeline/pose_search.h"

namespace sgalign {
namespace {

using model::Modalities;
using model::Modality;

std::vector<Modalities> DefaultModalitySets() {
  const Modalities p = Modalities::Of(Modality::kObject);
  const Modalities ps = p.With(Modality::kStructure);
  const Modalities psr = ps.With(Modality::kRelationship);
  return {p, ps, psr, Modalities::All()};
}

// Features of every sub-scene of the split in one setting; nullptr for a rejected scene.
// `graphs`, when not null, receives every sub-scene's graph in the setting's frame.
StatusOr<std::vector<std::shared_ptr<const SceneFeatures>>> BuildAllFeatures(
    const BenchmarkSplit& split, FrameSetting setting, const AttributeVocabulary& vocabulary,
    const FeatureOptions& options, int threads, std::vector<SceneGraph>* graphs = nullptr) {
  std::vector<std::shared_ptr<const SceneFeatures>> features(split.subscenes.size());
  if (graphs != nullptr) graphs->assign(split.subscenes.size(), SceneGraph{});
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  Status error;
  auto work = [&] {
    for (std::size_t i = next++; i < split.subscenes.size(); i = next++) {
      const SceneGraph& original = split.subscenes[i];
      SceneGraph moved;
      const SceneGraph* graph = &original;
      if (setting == FrameSetting::kMoved) {
        auto it = split.moved_transforms.find(original.scene_id);
        if (it == split.moved_transforms.end()) {
          std::lock_guard<std::mutex> lock(error_mutex);
          error = NotFound("no moved transform for sub-scene {}", original.scene_id);
          return;
        }
        moved = TransformedSceneGraph(original, it->second);
        graph = &moved;
      }
      auto built = BuildSceneFeatures(*graph, vocabulary, options);
      if (graphs != nullptr) (*graphs)[i] = *graph;
      if (built.ok()) {
        features[i] = std::make_shared<const SceneFeatures>(std::move(built).value());
      } else if (built.status().code() != StatusCode::kFailedPrecondition) {
        std::lock_guard<std::mutex> lock(error_mutex);
        error = built.status().WithContext(original.scene_id);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (!error.ok()) return error;
  return features;
}

// Row of each object id in a scene's features.
std::unordered_map<std::int32_t, int> RowIndex(const SceneFeatures& f) {
  std::unordered_map<std::int32_t, int> rows;
  for (int i = 0; i < f.num_objects(); ++i)
    rows.emplace(f.object_ids[static_cast<std::size_t>(i)], i);
  return rows;
}

struct CellAccumulators {
  NodeMatchingAccumulator overall;
  std::array<NodeMatchingAccumulator, kOverlapBins.size()> per_overlap;
  int skipped = 0;
  VerifiedRankingAccumulator verified;
  std::map<std::string, VerifiedRankingAccumulator> verified_variants;
  AssignmentAccumulator assignment;
  std::map<std::string, AssignmentAccumulator> variants;
  VerifiedRankingAccumulator refined;
  AssignmentAccumulator refined_assignment;
  int refined_pairs = 0;
  std::map<std::string, int> chosen_origins;  // the pose search's chosen hypothesis, by origin
  int frames_feasible = 0;                    // told shared, the frame hypothesis feasible
  int frames_supported = 0;                   // ... and borne out by the points
  // Per verified pair: the first pass's and the refined (polished) transform's errors against the
  // ground truth, degrees and metres.
  std::vector<std::array<double, 4>> transform_errors;
};

constexpr std::array<std::pair<AssignmentKind, const char*>, 3> kAssignmentKinds = {
    {{AssignmentKind::kTopK, "top1"},
     {AssignmentKind::kMutualNearest, "mutual_nn"},
     {AssignmentKind::kHungarian, "hungarian"}}};

std::string ThresholdKey(float t) { return fmt::format("{:.2f}", t); }

// The verified ranking and every assignment variant of one pair.
Status AddVerifiedPair(const PairSimilarity& sim, const SceneFeatures& src,
                       const SceneFeatures& ref, const std::vector<std::array<int, 2>>& anchors,
                       const NodeMatchingEvalConfig& config, const std::string& room,
                       CellAccumulators* acc, VerifiedMatching* first_pass) {
  MatchVerificationConfig verify = config.verification;
  verify.verify = true;
  const std::vector<float> src_radii = ObjectRadii(src);
  const std::vector<float> ref_radii = ObjectRadii(ref);
  SGALIGN_ASSIGN_OR_RETURN(VerifiedMatching verified,
                           VerifyNodeMatches(sim.src_ref, src.object_centres, ref.object_centres,
                                             verify, src_radii, ref_radii));
  MatchVerificationConfig plain_config = config.verification;
  plain_config.verify = false;
  SGALIGN_ASSIGN_OR_RETURN(
      VerifiedMatching plain,
      VerifyNodeMatches(sim.src_ref, src.object_centres, ref.object_centres, plain_config));
  acc->verified.AddPair(config.verification.verify ? verified : plain, anchors, room);
  VerifiedMatching& chosen = config.verification.verify ? verified : plain;
  AssignNodeMatches(sim.src_ref, config.verification.assignment, config.verification.min_similarity,
                    &chosen);
  acc->assignment.AddPair(chosen, anchors, src.num_objects(), ref.num_objects(), room);
  *first_pass = chosen;  // before the variants below re-assign it
  const auto add_variants = [&](VerifiedMatching* m, const std::string& prefix) {
    for (const auto& [kind, name] : kAssignmentKinds) {
      for (float t : config.assignment_thresholds) {
        AssignNodeMatches(sim.src_ref, kind, t, m);
        acc->variants[prefix + name + "/" + ThresholdKey(t)].AddPair(*m, anchors, src.num_objects(),
                                                                     ref.num_objects(), room);
      }
    }
  };
  add_variants(&verified, "verified/");
  add_variants(&plain, "plain/");
  std::vector<std::pair<std::string, MatchVerificationConfig>> wider;
  for (float radius : config.consistency_thresholds) {
    wider.emplace_back("verified_r" + ThresholdKey(radius), verify);
    wider.back().second.consistency_threshold = radius;
  }
  for (float factor : config.size_factors) {
    wider.emplace_back("verified_f" + ThresholdKey(factor), verify);
    wider.back().second.size_factor = factor;
  }
  for (float bonus : config.consistency_bonuses) {
    wider.emplace_back("verified_b" + ThresholdKey(bonus), verify);
    wider.back().second.consistency_bonus = bonus;
  }
  for (float threshold : config.verify_thresholds) {
    wider.emplace_back("verified_v" + ThresholdKey(threshold), verify);
    wider.back().second.fit.inlier_threshold = threshold;
  }
  for (int count : config.verify_candidate_counts) {
    wider.emplace_back("verified_c" + std::to_string(count), verify);
    wider.back().second.candidates = count;
  }
  for (const auto& [key, c] : wider) {
    SGALIGN_ASSIGN_OR_RETURN(VerifiedMatching m,
                             VerifyNodeMatches(sim.src_ref, src.object_centres, ref.object_centres,
                                               c, src_radii, ref_radii));
    acc->verified_variants[key].AddPair(m, anchors, room);
    add_variants(&m, key + "/");
  }
  return Status::Ok();
}

// An Align result in the rows of the features it was computed on (the eval's own features of
// the same graphs, so the rows agree): ranking, assignment and transform.
VerifiedMatching MatchingOf(const AlignResult& r, const SceneFeatures& src,
                            const SceneFeatures& ref) {
  const auto src_rows = RowIndex(src);
  const auto ref_rows = RowIndex(ref);
  VerifiedMatching m;
  m.verified = r.verified;
  m.transform = r.coarse_transform;
  m.ranking.resize(static_cast<std::size_t>(src.num_objects()));
  for (const NodeMatch& match : r.matches) {
    auto& ranked = m.ranking[static_cast<std::size_t>(src_rows.at(match.src_id))];
    for (const MatchCandidate& c : match.candidates) {
      ranked.push_back({ref_rows.at(c.ref_id), c.score, 0.F, c.consistent, 0.F});
    }
  }
  for (const AssignedMatch& a : r.assignment) {
    m.assignment.push_back({src_rows.at(a.src_id), ref_rows.at(a.ref_id), a.score});
    m.assignment_consistent.push_back(a.consistent ? 1 : 0);
  }
  for (std::int32_t id : r.unmatched_source) m.unmatched_src_rows.push_back(src_rows.at(id));
  for (std::int32_t id : r.unmatched_reference) m.unmatched_ref_rows.push_back(ref_rows.at(id));
  return m;
}

// The pipeline's Align of one pair, as the service runs it.
Status AddPipelinePair(const AlignmentPipeline& pipeline, const SceneGraph& src_graph,
                       const SceneGraph& ref_graph, const SceneFeatures& src,
                       const SceneFeatures& ref, const std::vector<std::array<int, 2>>& anchors,
                       model::Modalities modalities, const NodeMatchingEvalConfig& config,
                       FrameSetting setting, const Eigen::Matrix4f& truth, const std::string& room,
                       CellAccumulators* acc) {
  AlignOptions options = config.align;
  options.modalities = modalities.ToString();
  options.top_k = std::max(1, ref.num_objects());
  options.shared_frame = setting == FrameSetting::kSameFrame ? config.same_frame_shared
                                                             : config.moved_shared;
  SGALIGN_ASSIGN_OR_RETURN(const AlignResult r, pipeline.Align(src_graph, ref_graph, options));
  if (r.matches.size() != static_cast<std::size_t>(src.num_objects())) {
    return FailedPrecondition("the pipeline kept {} source objects, the evaluation {}",
                              r.matches.size(), src.num_objects());
  }
  const VerifiedMatching m = MatchingOf(r, src, ref);
  if (r.trace.first_pass_verified) {
    acc->transform_errors.push_back(
        {RelativeRotationErrorDeg(r.trace.first_pass_transform, truth),
         RelativeTranslationErrorCm(r.trace.first_pass_transform, truth) / 100.0,
         RelativeRotationErrorDeg(r.coarse_transform, truth),
         RelativeTranslationErrorCm(r.coarse_transform, truth) / 100.0});
  }
  acc->refined.AddPair(m, anchors, room);
  acc->refined_assignment.AddPair(m, anchors, src.num_objects(), ref.num_objects(), room);
  if (r.refined) ++acc->refined_pairs;
  if (r.trace.chosen >= 0 && r.trace.chosen < static_cast<int>(r.trace.hypotheses.size())) {
    ++acc->chosen_origins[r.trace.hypotheses[static_cast<std::size_t>(r.trace.chosen)].origin];
  }
  // The frame hypothesis comes first when the request says the frame is shared.
  if (options.shared_frame && !r.trace.hypotheses.empty() &&
      r.trace.hypotheses.front().origin == PoseOriginName(PoseOrigin::kSharedFrame) &&
      r.trace.hypotheses.front().feasible) {
    ++acc->frames_feasible;
    if (r.trace.frame_supported) ++acc->frames_supported;
  }
  return Status::Ok();
}

Status EvaluateSetting(const BenchmarkSplit& split, GraphSet set, FrameSetting setting,
                       const EvaluatedModel& evaluated,
                       const std::vector<Modalities>& modality_sets,
                       const NodeMatchingEvalConfig& config, int threads,
                       std::vector<NodeMatchingCell>* cells) {
  const bool refine = evaluated.pipeline != nullptr;
  std::vector<SceneGraph> graphs;
  SGALIGN_ASSIGN_OR_RETURN(
      auto features, BuildAllFeatures(split, setting, *evaluated.vocabulary, evaluated.features,
                                      threads, refine ? &graphs : nullptr));
  const std::size_t num_sets = modality_sets.size();
  std::vector<std::vector<CellAccumulators>> per_thread(
      static_cast<std::size_t>(std::max(threads, 1)), std::vector<CellAccumulators>(num_sets));
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  Status error;
  auto work = [&](std::size_t thread_index) {
    std::vector<CellAccumulators>& acc = per_thread[thread_index];
    model::EmbeddingWorkspace workspace;
    model::SceneEmbeddings src_emb;
    model::SceneEmbeddings ref_emb;
    for (std::size_t p = next++; p < split.pairs.size(); p = next++) {
      const SubscenePair& pair = split.pairs[p];
      auto si = split.index.find(pair.src_id);
      auto ri = split.index.find(pair.ref_id);
      const SceneFeatures* src = si == split.index.end() ? nullptr : features[si->second].get();
      const SceneFeatures* ref = ri == split.index.end() ? nullptr : features[ri->second].get();
      std::vector<std::array<int, 2>> anchors;
      if (src != nullptr && ref != nullptr) {
        const auto src_rows = RowIndex(*src);
        const auto ref_rows = RowIndex(*ref);
        for (std::int32_t id : pair.anchor_ids) {
          auto a = src_rows.find(id);
          auto b = ref_rows.find(id);
          if (a != src_rows.end() && b != ref_rows.end()) anchors.push_back({a->second, b->second});
        }
      }
      if (anchors.empty()) {
        for (auto& a : acc) ++a.skipped;
        continue;
      }
      const int bin = OverlapBin(pair.overlap);
      const std::string& room = RoomOf(split, pair.src_id);
      for (std::size_t m = 0; m < num_sets; ++m) {
        Status s =
            evaluated.model->Embed(*src, src->centre, modality_sets[m], &workspace, &src_emb);
        if (s.ok())
          s = evaluated.model->Embed(*ref, src->centre, modality_sets[m], &workspace, &ref_emb);
        if (!s.ok()) {
          std::lock_guard<std::mutex> lock(error_mutex);
          error = s.WithContext(pair.src_id + " / " + pair.ref_id);
          return;
        }
        const PairSimilarity sim = ComputePairSimilarity(src_emb.joint, ref_emb.joint);
        acc[m].overall.AddPair(sim, anchors, room);
        if (bin >= 0) acc[m].per_overlap[static_cast<std::size_t>(bin)].AddPair(sim, anchors, room);
        VerifiedMatching first_pass;
        s = AddVerifiedPair(sim, *src, *ref, anchors, config, room, &acc[m], &first_pass);
        if (s.ok() && refine) {
          const Eigen::Matrix4f truth =
              setting == FrameSetting::kMoved
                  ? Eigen::Matrix4f(split.moved_transforms.at(pair.ref_id) *
                                    InverseRigidTransform(split.moved_transforms.at(pair.src_id)))
                  : Eigen::Matrix4f::Identity();
          s = AddPipelinePair(*evaluated.pipeline, graphs[si->second], graphs[ri->second], *src,
                              *ref, anchors, modality_sets[m], config, setting, truth, room,
                              &acc[m]);
        }
        if (!s.ok()) {
          std::lock_guard<std::mutex> lock(error_mutex);
          error = s.WithContext(pair.src_id + " / " + pair.ref_id);
          return;
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, static_cast<std::size_t>(t));
  work(0);
  for (auto& t : pool) t.join();
  if (!error.ok()) return error;

  for (std::size_t m = 0; m < num_sets; ++m) {
    CellAccumulators total;
    for (auto& thread_acc : per_thread) {
      total.overall.Merge(thread_acc[m].overall);
      for (std::size_t b = 0; b < kOverlapBins.size(); ++b) {
        total.per_overlap[b].Merge(thread_acc[m].per_overlap[b]);
      }
      total.skipped += thread_acc[m].skipped;
      total.verified.Merge(thread_acc[m].verified);
      for (const auto& [key, v] : thread_acc[m].verified_variants)
        total.verified_variants[key].Merge(v);
      total.assignment.Merge(thread_acc[m].assignment);
      for (const auto& [key, a] : thread_acc[m].variants) total.variants[key].Merge(a);
      total.refined.Merge(thread_acc[m].refined);
      total.refined_assignment.Merge(thread_acc[m].refined_assignment);
      total.refined_pairs += thread_acc[m].refined_pairs;
      for (const auto& [origin, n] : thread_acc[m].chosen_origins) total.chosen_origins[origin] += n;
      total.frames_feasible += thread_acc[m].frames_feasible;
      total.frames_supported += thread_acc[m].frames_supported;
      total.transform_errors.insert(total.transform_errors.end(),
                                    thread_acc[m].transform_errors.begin(),
                                    thread_acc[m].transform_errors.end());
    }
    NodeMatchingCell cell;
    cell.set = set;
    cell.setting = setting;
    cell.modalities = modality_sets[m];
    cell.all_modalities = modality_sets[m] == evaluated.model->info().trained;
    cell.overall = total.overall.Finish();
    for (std::size_t b = 0; b < kOverlapBins.size(); ++b) {
      cell.per_overlap[b] = total.per_overlap[b].Finish();
    }
    cell.skipped_pairs = total.skipped;
    cell.verified = total.verified.Finish();
    for (const auto& [key, v] : total.verified_variants) cell.verified_variants[key] = v.Finish();
    cell.assignment = total.assignment.Finish();
    for (const auto& [key, a] : total.variants) cell.assignment_variants[key] = a.Finish();
    if (refine) {
      cell.has_refined = true;
      cell.refined = total.refined.Finish();
      cell.refined_assignment = total.refined_assignment.Finish();
      cell.refined_pairs = total.refined_pairs;
      cell.chosen_origins = total.chosen_origins;
      cell.frames_feasible = total.frames_feasible;
      cell.frames_supported = total.frames_supported;
      cell.transform_errors = std::move(total.transform_errors);
    }
    cells->push_back(cell);
  }
  return Status::Ok();
}

nlohmann::json MetricsJson(const NodeMatchingMetrics& m) {
  nlohmann::json j;
  j["pairs"] = m.pairs;
  j["anchors"] = m.anchors;
  j["mrr"] = m.mrr;
  for (int k = 0; k < 5; ++k)
    j["hits@" + std::to_string(k + 1)] = m.hits[static_cast<std::size_t>(k)];
  j["mrr_ci"] = m.mrr_ci;
  j["hits@1_ci"] = m.hits1_ci;
  j["mrr_ref_only"] = m.mrr_ref_only;
  for (int k = 0; k < 5; ++k) {
    j["hits@" + std::to_string(k + 1) + "_ref_only"] = m.hits_ref_only[static_cast<std::size_t>(k)];
  }
  j["sgar_top2"] = m.sgar_top2;
  j["sgar_top50"] = m.sgar_top50;
  j["sgar_all"] = m.sgar_all;
  j["igar"] = m.igar;
  return j;
}

// Per room, each figure's {sum of values, sum of weights}: what a paired comparison of two
// reports on the same split resamples (scripts/compare-pipelines.py).
nlohmann::json ByRoomJson(
    std::initializer_list<std::pair<const char*, const GroupedSums*>> figures) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, sums] : figures) {
    for (const auto& [room, s] : sums->sums()) j[room][name] = {s[0], s[1]};
  }
  return j;
}

nlohmann::json VerifiedJson(const VerifiedRankingMetrics& m) {
  nlohmann::json j;
  j["pairs"] = m.pairs;
  j["anchors"] = m.anchors;
  j["verified_pairs"] = m.verified_pairs;
  j["mrr"] = m.mrr;
  for (int k = 0; k < 5; ++k)
    j["hits@" + std::to_string(k + 1)] = m.hits[static_cast<std::size_t>(k)];
  j["mrr_ci"] = m.mrr_ci;
  j["hits@1_ci"] = m.hits1_ci;
  j["sgar_top2"] = m.sgar_top2;
  j["sgar_top50"] = m.sgar_top50;
  j["sgar_all"] = m.sgar_all;
  j["by_room"] = ByRoomJson({{"rr", &m.rr_by_room}, {"hits@1", &m.hits1_by_room}});
  return j;
}

// Summary of the verified pairs' transform errors: columns 0/1 the first pass's (degrees,
// metres), 2/3 the polished one's.
nlohmann::json TransformErrorsJson(std::vector<std::array<double, 4>> e) {
  nlohmann::json j;
  j["pairs"] = e.size();
  const auto summary = [&](std::size_t rot, std::size_t trans) {
    std::vector<double> deg;
    int off = 0;
    int turned = 0;
    for (const auto& x : e) {
      deg.push_back(x[rot]);
      off += x[rot] > 1.0 || x[trans] > 0.1 ? 1 : 0;
      turned += x[rot] > 30.0 ? 1 : 0;
    }
    std::sort(deg.begin(), deg.end());
    const auto at = [&](double q) {
      return deg.empty() ? 0.0
                         : deg[static_cast<std::size_t>(q * static_cast<double>(deg.size() - 1))];
    };
    return nlohmann::json{{"median_deg", at(0.5)},
                          {"p90_deg", at(0.9)},
                          {"over_1deg_or_10cm", off},
                          {"over_30deg", turned}};
  };
  j["first_pass"] = summary(0, 1);
  j["polished"] = summary(2, 3);
  return j;
}

nlohmann::json AssignmentJson(const AssignmentMetrics& m) {
  nlohmann::json j;
  j["pairs"] = m.pairs;
  j["assigned"] = m.assigned;
  j["correct"] = m.correct;
  j["anchors"] = m.anchors;
  j["precision"] = m.precision;
  j["recall"] = m.recall;
  j["f1"] = m.f1;
  j["f1_ci"] = m.f1_ci;
  j["without_counterpart"] = m.without_counterpart;
  j["unmatched_accuracy"] = m.unmatched_accuracy;
  j["by_room"] = ByRoomJson({{"f1", &m.f1_by_room}});
  return j;
}

}  // namespace

std::string_view FrameSettingName(FrameSetting setting) {
  return setting == FrameSetting::kSameFrame ? "same_frame" : "moved";
}

int OverlapBin(double overlap) {
  const double pct = overlap * 100.0;
  if (pct < 10.0) return -1;
  if (pct < 30.0) return 0;
  if (pct < 40.0) return 1;
  if (pct < 50.0) return 2;
  if (pct < 60.0) return 3;
  return 4;
}

std::string ModalitiesKey(Modalities modalities, bool all) {
  if (all) return "all";
  std::string key = modalities.ToString();
  std::replace(key.begin(), key.end(), ',', '+');
  return key;
}

StatusOr<std::vector<NodeMatchingCell>> EvaluateNodeMatching(
    const std::filesystem::path& dataset_root, const EvaluatedModel& evaluated,
    const NodeMatchingEvalConfig& config) {
  if (evaluated.model == nullptr || evaluated.vocabulary == nullptr) {
    return InvalidArgument("node-matching evaluation needs a model and its vocabulary");
  }
  // Each asked-for set restricted to the model's modalities (the graph-only model has no P), the
  // empty and repeated ones left out.
  const Modalities trained = evaluated.model->info().trained;
  std::vector<Modalities> modality_sets;
  for (const Modalities m :
       config.modality_sets.empty() ? DefaultModalitySets() : config.modality_sets) {
    Modalities usable;
    for (const Modality k : model::kModalityOrder) {
      if (m.Has(k) && trained.Has(k)) usable = usable.With(k);
    }
    if (!usable.empty() &&
        std::find(modality_sets.begin(), modality_sets.end(), usable) == modality_sets.end()) {
      modality_sets.push_back(usable);
    }
  }
  std::vector<NodeMatchingCell> cells;
  for (GraphSet set : config.sets) {
    SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split,
                             LoadBenchmarkSplit(dataset_root, config.split, set));
    for (FrameSetting setting : config.settings) {
      SGALIGN_RETURN_IF_ERROR(EvaluateSetting(split, set, setting, evaluated, modality_sets, config,
                                              std::max(config.threads, 1), &cells));
    }
  }
  return cells;
}

nlohmann::json NodeMatchingJson(const std::vector<NodeMatchingCell>& cells) {
  nlohmann::json root = nlohmann::json::object();
  for (const NodeMatchingCell& c : cells) {
    nlohmann::json entry = MetricsJson(c.overall);
    entry["skipped_pairs"] = c.skipped_pairs;
    nlohmann::json bins = nlohmann::json::object();
    for (std::size_t b = 0; b < kOverlapBins.size(); ++b) {
      bins[kOverlapBins[b]] = MetricsJson(c.per_overlap[b]);
    }
    entry["per_overlap"] = bins;
    entry["verified"] = VerifiedJson(c.verified);
    for (const auto& [key, v] : c.verified_variants)
      entry["verified_variants"][key] = VerifiedJson(v);
    entry["assignment"] = AssignmentJson(c.assignment);
    if (c.has_refined) {
      entry["refined"] = VerifiedJson(c.refined);
      entry["refined"]["refined_pairs"] = c.refined_pairs;
      entry["refined"]["chosen_origins"] = c.chosen_origins;
      entry["refined"]["shared_frame"] = {{"feasible", c.frames_feasible},
                                          {"supported", c.frames_supported}};
      entry["refined_assignment"] = AssignmentJson(c.refined_assignment);
      entry["refined"]["transform_errors"] = TransformErrorsJson(c.transform_errors);
    }
    nlohmann::json variants = nlohmann::json::object();
    for (const auto& [key, a] : c.assignment_variants) {
      variants[nlohmann::json::json_pointer("/" + key)] = AssignmentJson(a);
    }
    entry["assignment_variants"] = variants;
    root[std::string(FrameSettingName(c.setting))][std::string(GraphSetName(c.set))]
        [ModalitiesKey(c.modalities, c.all_modalities)] = entry;
  }
  return root;
}

}  // namespace sgalign
