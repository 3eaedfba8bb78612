// `sgalign eval`: the benchmark report of benchmark.md for a model on one split.
//
//   sgalign eval DATASET [--model M.safetensors] [--vocab data/vocab/attributes-v1.txt]
//                (default: the shipped sgalign-inv and its vocabulary; tools/model_options.h)
//                [--tasks node_matching] [--split val | --split test --final] [--sets all]
//                [--settings same_frame,moved]
//                [--json docs/results.json] [--markdown docs/results.md] [--notes FILE]
//                [--threads N] [--refine-model W.safetensors] [--same-frame-shared BOOL]
//                [--precision fp32|bf16]
//
// The report is one JSON document: "meta" (command, data set, preset, seed, model, machine)
// plus one section per task; the markdown is rendered from that JSON only (sgalign/eval/
// report.h). Discipline (benchmark.md "Splits and discipline"): the default split is validation,
// where anything may be tuned; the test split runs only with --final, and every such run is
// appended to DATASET/test-runs.jsonl (model fingerprint, command, date), so that the report can
// say how many times test was run for this model (meta.test_runs_of_model). A task is an entry of
// kTasks: its name for --tasks, the function that adds its section to the report and the renderer
// of its markdown section. Tasks run in the order given.
#include <fmt/format.h>
#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "sgalign/eval/bootstrap.h"
#include "sgalign/eval/changes_eval.h"
#include "sgalign/eval/geometry_eval.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/eval/localization_eval.h"
#include "sgalign/eval/mosaicking_eval.h"
#include "sgalign/eval/node_matching_eval.h"
#include "sgalign/eval/report.h"
#include "sgalign/io/file_io.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/model/shipped_models.h"
#include "sgalign/pipeline/options.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/deterministic_random.h"
#include "tools/commands.h"
#include "tools/model_options.h"

namespace sgalign::cli {
namespace {

constexpr GraphSet kAllSets[] = {
    GraphSet::kGroundTruth,    GraphSet::kRelationshipsRemoved,
    GraphSet::kObjectsRemoved, GraphSet::kRelationshipsAndObjectsRemoved,
    GraphSet::kWrongLabels,    GraphSet::kWrongLabelsAndRelationships,
    GraphSet::kPredicted};

struct EvalArgs {
  std::string dataset;
  std::string model_path;
  std::string vocab_path;
  std::string json_path;
  std::string markdown_path;
  std::string notes_path;
  std::vector<std::string> tasks = {"node_matching"};
  std::string split = "val";
  bool final_run = false;  // --final: the one run on test this model gets
  std::vector<std::string> sets = {"all"};
  std::vector<std::string> settings = {"same_frame", "moved"};
  int threads = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  std::string command_line;
  int geometry_pairs = 0;  // geometry task: a seeded sample of the overlapping pairs (0 = all)
  int geometry_scans = 0;  // geometry task: mosaics of the first N scans (0 = all)
  // node_matching task: further consistency thresholds (m) of verified variants
  std::vector<float> consistency_variants;
  std::vector<float> size_factor_variants;  // node_matching task: further size factors
  std::vector<float> bonus_variants;        // node_matching task: further ranking bonuses
  // The world-frame model of the pipeline's pose search (pose_search.h), as the service pairs
  // it with the pose-invariant model; empty: none.
  std::string refine_model_path;
  PoseSearchConfig pose_search;   // the shipped settings; `sgalign tune` varies them
  bool same_frame_shared = true;  // node_matching: the same-frame setting says so to Align
  bool moved_shared = false;       // node_matching: the moved setting says so too (diagnostic)
  // geometry task: which parts run
  std::vector<std::string> geometry_parts = {"overlap_check", "registration", "mosaicking"};
  // --precision: the object encoder's arithmetic in every model this command loads
  model::kernels::Precision precision = model::kernels::Precision::kFp32;
  // mosaicking task (mosaicking_eval.h): scans (0 = all), screening, pose graph, corruption
  int mosaic_scans = 0;
  int mosaic_batch = 0;
  PairScreeningConfig mosaic_screening;
  PoseGraphConfig mosaic_pose_graph;
  std::string mosaic_pose_graph_model = "4dof";
  double mosaic_corrupt_fraction = 0.1;
  // changes task (changes_eval.h): rescans (0 = all), and the threshold grid for tuning
  int changes_rescans = 0;
  bool changes_grid = false;
  // localization task (localization_eval.h): Table 7's scenarios, the first N sub-scenes of
  // the split for (i) and the first N rescans for (ii) and (iii) (0 = all)
  std::vector<std::string> localization_scenarios = {"unchanged", "changed_scan",
                                                     "changed_local"};
  int localization_subscenes = 0;
  int localization_rescans = 0;
  MapRefinementConfig localization_refinement;  // the map refinement (localization.h)
};

// What every task shares: the parsed arguments and the loaded model with its pre-processing.
struct EvalContext {
  const EvalArgs* args = nullptr;
  std::vector<GraphSet> sets;
  std::vector<FrameSetting> settings;
  std::unique_ptr<model::SgalignerModel> model;
  std::unique_ptr<model::SgalignerModel> frame_model;  // --refine-model
  AttributeVocabulary vocabulary;
  // The service's pipeline of the same model(s), feature cache on: node matching's 'refined'
  // entries are its Align.
  std::unique_ptr<AlignmentPipeline> pipeline;
  EvaluatedModel evaluated;  // points into model, vocabulary and pipeline
};

// One section of the report: Run adds report[name] (and may add meta entries).
struct EvalTask {
  const char* name;
  Status (*run)(const EvalContext& context, nlohmann::json* report);
  std::string (*render)(const nlohmann::json& report);
};

Status RunNodeMatchingTask(const EvalContext& context, nlohmann::json* report) {
  NodeMatchingEvalConfig config;
  config.split = context.args->split;
  config.sets = context.sets;
  config.consistency_thresholds = context.args->consistency_variants;
  config.size_factors = context.args->size_factor_variants;
  config.consistency_bonuses = context.args->bonus_variants;
  config.same_frame_shared = context.args->same_frame_shared;
  config.moved_shared = context.args->moved_shared;
  config.settings = context.settings;
  config.threads = context.args->threads;
  // The assignment's floor as the service applies it to this model (pipeline.h).
  config.verification.min_similarity = DefaultMinSimilarity(context.model->info().variant);
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_ASSIGN_OR_RETURN(auto cells,
                           EvaluateNodeMatching(context.args->dataset, context.evaluated, config));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  (*report)["node_matching"] = NodeMatchingJson(cells);
  (*report)["meta"]["node_matching_seconds"] = fmt::format("{:.1f}", seconds);
  return Status::Ok();
}

// Overlap check, registration (K = 1, 2, 3) and mosaicking, SGAligner vs the full-cloud
// baseline (geometry_eval.h), through the serving pipeline with its feature cache off, so every
// pair's time includes pre-processing.
Status RunGeometryTask(const EvalContext& context, nlohmann::json* report) {
  GeometryEvalConfig config;
  config.split = context.args->split;
  const auto has = [&](FrameSetting s) {
    return std::find(context.settings.begin(), context.settings.end(), s) != context.settings.end();
  };
  config.same_frame = has(FrameSetting::kSameFrame);
  config.moved = has(FrameSetting::kMoved);
  config.max_pairs = context.args->geometry_pairs;
  config.max_scans = context.args->geometry_scans;
  const auto part = [&](const char* name) {
    const auto& parts = context.args->geometry_parts;
    return std::find(parts.begin(), parts.end(), name) != parts.end();
  };
  config.overlap_check = part("overlap_check");
  config.registration = part("registration");
  config.mosaicking = part("mosaicking");
  config.threads = context.args->threads;
  config.progress = [](const std::string& stage, int done, int total) {
    std::cerr << "\rgeometry: " << stage << " " << done << "/" << total
              << (done == total ? "\n" : "") << std::flush;
  };
  PipelineConfig pipeline_config;
  pipeline_config.model_path = context.args->model_path;
  pipeline_config.vocabulary_path = context.args->vocab_path;
  pipeline_config.refinement_model_path = context.args->refine_model_path;
  pipeline_config.pose_search = context.args->pose_search;
  pipeline_config.precision = context.args->precision;
  pipeline_config.feature_cache_entries = 0;
  SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pipeline_config));
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_ASSIGN_OR_RETURN(GeometryEvalResult result,
                           EvaluateGeometry(context.args->dataset, *pipeline, config));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report->update(GeometryEvalJson(result));
  (*report)["meta"]["geometry_seconds"] = fmt::format("{:.1f}", seconds);
  return Status::Ok();
}

// Global mosaicking (mosaicking_eval.h): each scan's sub-scenes as one mosaic job through the
// serving pipeline (ScreenMosaic, Register, CombineMosaic), in the moved setting when --settings
// has it (else the same frame), with its feature cache on as the service has it.
Status RunMosaickingTask(const EvalContext& context, nlohmann::json* report) {
  MosaickingEvalConfig config;
  config.split = context.args->split;
  config.moved = std::find(context.settings.begin(), context.settings.end(),
                           FrameSetting::kMoved) != context.settings.end();
  config.max_scans = context.args->mosaic_scans;
  config.batch_subscenes = context.args->mosaic_batch;
  config.corrupt_fraction = context.args->mosaic_corrupt_fraction;
  config.options.screening = context.args->mosaic_screening;
  config.options.pose_graph = context.args->mosaic_pose_graph;
  config.options.pose_graph.model = context.args->mosaic_pose_graph_model == "6dof"
                                        ? PoseGraphModel::kRigid
                                        : PoseGraphModel::kYawTranslation;
  config.threads = context.args->threads;
  config.progress = [](int done, int total) {
    std::cerr << "\rmosaicking: scan " << done << "/" << total << (done == total ? "\n" : "")
              << std::flush;
  };
  PipelineConfig pipeline_config;
  pipeline_config.model_path = context.args->model_path;
  pipeline_config.vocabulary_path = context.args->vocab_path;
  pipeline_config.refinement_model_path = context.args->refine_model_path;
  pipeline_config.pose_search = context.args->pose_search;
  pipeline_config.precision = context.args->precision;
  SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pipeline_config));
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_ASSIGN_OR_RETURN(MosaickingEvalResult result,
                           EvaluateMosaicking(context.args->dataset, *pipeline, config));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  (*report)["mosaicking"] = MosaickingJson(result);
  (*report)["meta"]["mosaicking_seconds"] = fmt::format("{:.1f}", seconds);
  return Status::Ok();
}

// Change detection (changes_eval.h): every rescan of the split against its reference scan
// through the serving pipeline's Register and Align, then the classification a changes job runs.
Status RunChangesTask(const EvalContext& context, nlohmann::json* report) {
  ChangesEvalConfig config;
  config.split = context.args->split;
  config.max_rescans = context.args->changes_rescans;
  if (context.args->changes_grid) config.grid = ChangesThresholdGrid(config.options.config);
  config.threads = context.args->threads;
  config.progress = [](int done, int total) {
    std::cerr << "\rchanges: rescan " << done << "/" << total << (done == total ? "\n" : "")
              << std::flush;
  };
  PipelineConfig pipeline_config;
  pipeline_config.model_path = context.args->model_path;
  pipeline_config.vocabulary_path = context.args->vocab_path;
  pipeline_config.refinement_model_path = context.args->refine_model_path;
  pipeline_config.pose_search = context.args->pose_search;
  pipeline_config.precision = context.args->precision;
  SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pipeline_config));
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_ASSIGN_OR_RETURN(ChangesEvalResult result,
                           EvaluateChanges(context.args->dataset, *pipeline, config));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  (*report)["changes"] = ChangesJson(result);
  (*report)["meta"]["changes_seconds"] = fmt::format("{:.1f}", seconds);
  return Status::Ok();
}

// Localisation in a prior map (localization_eval.h, the paper's Table 7): (i) each sub-scene of
// the split against its whole scan, (ii) each rescan against its reference scan, (iii) rescans'
// sub-scenes against their reference's, through Localize, the code a localize job runs, in the
// frame settings of --settings.
Status RunLocalizationTask(const EvalContext& context, nlohmann::json* report) {
  LocalizationEvalConfig config;
  config.split = context.args->split;
  const auto has = [&](FrameSetting s) {
    return std::find(context.settings.begin(), context.settings.end(), s) != context.settings.end();
  };
  config.same_frame = has(FrameSetting::kSameFrame);
  config.moved = has(FrameSetting::kMoved);
  config.scenarios.clear();
  for (const std::string& name : context.args->localization_scenarios) {
    SGALIGN_ASSIGN_OR_RETURN(const LocalizationScenario scenario, ParseLocalizationScenario(name));
    config.scenarios.push_back(scenario);
  }
  config.max_subscenes = context.args->localization_subscenes;
  config.max_rescans = context.args->localization_rescans;
  config.options.refinement = context.args->localization_refinement;
  config.threads = context.args->threads;
  config.progress = [](int done, int total) {
    std::cerr << "\rlocalization: " << done << "/" << total << (done == total ? "\n" : "")
              << std::flush;
  };
  PipelineConfig pipeline_config;
  pipeline_config.model_path = context.args->model_path;
  pipeline_config.vocabulary_path = context.args->vocab_path;
  pipeline_config.refinement_model_path = context.args->refine_model_path;
  pipeline_config.pose_search = context.args->pose_search;
  pipeline_config.precision = context.args->precision;
  SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pipeline_config));
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_ASSIGN_OR_RETURN(LocalizationEvalResult result,
                           EvaluateLocalization(context.args->dataset, *pipeline, config));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  (*report)["localization"] = LocalizationJson(result);
  (*report)["meta"]["localization_seconds"] = fmt::format("{:.1f}", seconds);
  return Status::Ok();
}

constexpr EvalTask kTasks[] = {
    {"node_matching", RunNodeMatchingTask, RenderNodeMatchingMarkdown},
    {"geometry", RunGeometryTask, RenderGeometryMarkdown},
    {"mosaicking", RunMosaickingTask, RenderMosaickingMarkdown},
    {"changes", RunChangesTask, RenderChangesMarkdown},
    {"localization", RunLocalizationTask, RenderLocalizationMarkdown},
};

StatusOr<std::vector<const EvalTask*>> ParseTasks(const std::vector<std::string>& names) {
  std::vector<const EvalTask*> tasks;
  for (const std::string& n : names) {
    const EvalTask* found = nullptr;
    for (const EvalTask& t : kTasks) {
      if (n == t.name) found = &t;
    }
    if (found == nullptr) {
      std::string known;
      for (const EvalTask& t : kTasks) known += (known.empty() ? "" : ", ") + std::string(t.name);
      return InvalidArgument("unknown task '{}' ({})", n, known);
    }
    tasks.push_back(found);
  }
  return tasks;
}

StatusOr<std::vector<GraphSet>> ParseSets(const std::vector<std::string>& names) {
  std::vector<GraphSet> sets;
  for (const std::string& n : names) {
    if (n == "all") return std::vector<GraphSet>(std::begin(kAllSets), std::end(kAllSets));
    SGALIGN_ASSIGN_OR_RETURN(GraphSet set, GraphSetFromName(n));
    sets.push_back(set);
  }
  return sets;
}

StatusOr<std::vector<FrameSetting>> ParseSettings(const std::vector<std::string>& names) {
  std::vector<FrameSetting> settings;
  for (const std::string& s : names) {
    if (s == "same_frame") {
      settings.push_back(FrameSetting::kSameFrame);
    } else if (s == "moved") {
      settings.push_back(FrameSetting::kMoved);
    } else {
      return InvalidArgument("unknown setting '{}' (same_frame, moved)", s);
    }
  }
  return settings;
}

std::string MachineDescription() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname u{};
  uname(&u);
  return fmt::format("{}, {} hardware threads, {} {}", cpu, std::thread::hardware_concurrency(),
                     u.sysname, u.machine);
}

std::string Today() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &utc);
  return buf;
}

nlohmann::json DatasetManifest(const std::string& dataset) {
  std::ifstream in(std::filesystem::path(dataset) / "manifest.json");
  if (!in) return nlohmann::json::object();
  auto j = nlohmann::json::parse(in, nullptr, false);
  return j.is_discarded() || !j.is_object() ? nlohmann::json::object() : j;
}

// Creates the file's folder if it is missing: a report of a long run (a --final one recorded in
// the ledger already) is not lost to a folder nobody made.
Status WriteText(const std::string& path, const std::string& text) {
  const std::filesystem::path tmp = path + ".tmp";
  if (const std::filesystem::path folder = std::filesystem::path(path).parent_path();
      !folder.empty()) {
    std::error_code made;
    std::filesystem::create_directories(folder, made);
    if (made) return IoError("cannot create {} for {}: {}", folder.string(), path, made.message());
  }
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return IoError("cannot write {}", path);
    out << text;
    if (!out) return IoError("cannot write {}", path);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return IoError("cannot rename {} to {}: {}", tmp.string(), path, ec.message());
  return Status::Ok();
}

// Loads the model and its vocabulary; the pre-processing follows the model's metadata.
Status LoadModel(const EvalArgs& args, EvalContext* context) {
  model::ModelOptions model_options;
  model_options.precision = args.precision;
  SGALIGN_ASSIGN_OR_RETURN(context->model,
                           model::SgalignerModel::Load(args.model_path, model_options));
  SGALIGN_ASSIGN_OR_RETURN(context->vocabulary, AttributeVocabulary::Load(args.vocab_path));
  const model::ModelInfo& info = context->model->info();
  if (context->vocabulary.size() != info.vocab_size) {
    return FailedPrecondition("vocabulary {} has {} terms, the model {} expects {}",
                              args.vocab_path, context->vocabulary.size(), args.model_path,
                              info.vocab_size);
  }
  EvaluatedModel& e = context->evaluated;
  e.name = info.variant;
  e.model = context->model.get();
  e.vocabulary = &context->vocabulary;
  e.features = model::ModelFeatureOptions(info);
  if (!args.refine_model_path.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(context->frame_model,
                             model::SgalignerModel::Load(args.refine_model_path, model_options));
    const model::ModelInfo& frame = context->frame_model->info();
    if (model::InputFrame(frame) != FeatureFrame::kWorld) {
      return InvalidArgument("--refine-model {} is not a world-frame model (variant '{}')",
                             args.refine_model_path, frame.variant);
    }
    if (frame.vocab_size != info.vocab_size) {
      return FailedPrecondition("--refine-model {} expects {} vocabulary terms, the model {}",
                                args.refine_model_path, frame.vocab_size, info.vocab_size);
    }
  }
  PipelineConfig pipeline_config;
  pipeline_config.model_path = args.model_path;
  pipeline_config.vocabulary_path = args.vocab_path;
  pipeline_config.refinement_model_path = args.refine_model_path;
  pipeline_config.pose_search = args.pose_search;
  pipeline_config.precision = args.precision;
  pipeline_config.feature_cache_entries = 8192;
  SGALIGN_ASSIGN_OR_RETURN(context->pipeline, CreateAlignmentPipeline(pipeline_config));
  e.pipeline = context->pipeline.get();
  return Status::Ok();
}

// A file as the report names it: relative to the working directory when it lies under it (a
// shipped model found next to the executable has an absolute path that names the machine, not
// the file), else as given.
std::string ReportPath(const std::string& path) {
  if (path.empty()) return path;
  std::error_code ec;
  const std::filesystem::path rel =
      std::filesystem::proximate(std::filesystem::path(path), std::filesystem::current_path(), ec);
  if (ec || rel.empty() || *rel.begin() == "..") return path;
  return rel.generic_string();
}

nlohmann::json MetaJson(const EvalArgs& args, const EvalContext& context) {
  const nlohmann::json manifest = DatasetManifest(args.dataset);
  const model::ModelInfo& info = context.model->info();
  nlohmann::json meta = {
      {"command", args.command_line},
      {"dataset", args.dataset},
      {"preset", manifest.contains("preset") ? manifest["preset"] : nlohmann::json("unknown")},
      {"seed", manifest.contains("seed") ? manifest["seed"] : nlohmann::json("unknown")},
      {"split", args.split},
      {"model", ReportPath(args.model_path)},
      {"precision", std::string(model::kernels::PrecisionName(args.precision))},
      {"model_variant", info.variant},
      {"model_num_points", context.evaluated.features.num_points},
      {"model_structure_edges",
       std::string(StructureEdgesName(context.evaluated.features.structure_edges))},
      {"vocabulary", context.vocabulary.Identity()},
      {"machine", MachineDescription()},
      {"threads", args.threads},
      {"date", Today()}};
  // Generated sets made before the key existed have labels-only noise (iv)/(v).
  if (manifest.contains("generator")) {
    meta["noise_wrong_label_attributes"] = manifest.value("wrong_label_attributes", false);
  }
  const PoseSearchConfig& ps = args.pose_search;
  meta["pose_search"] = {{"hypotheses", ps.hypotheses},
                         {"coarse_distance", ps.coarse_distance},
                         {"fine_distance", ps.fine_distance},
                         {"points_per_object", ps.points_per_object},
                         {"max_tilt", ps.max_tilt},
                         {"yaw_steps", ps.yaw_steps},
                         {"screening_stride", ps.screening_stride}};
  meta["same_frame_shared"] = args.same_frame_shared;
  if (args.moved_shared) meta["moved_shared"] = true;
  // Only what the file records: sgalign-inv's structure features have no root.
  if (!info.structure_root.empty()) meta["model_structure_root"] = info.structure_root;
  if (context.frame_model) {
    meta["refinement_model"] = ReportPath(args.refine_model_path);
    meta["refinement_model_variant"] = context.frame_model->info().variant;
  }
  return meta;
}

constexpr const char* kTestLedger = "test-runs.jsonl";

// "fnv1a64:<hex>" of the model file's bytes: the same weights under any path or name.
StatusOr<std::string> ModelFingerprint(const std::string& path) {
  SGALIGN_ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path, std::uintmax_t{1} << 32));
  return fmt::format("fnv1a64:{:016x}", Fnv1a64(bytes));
}

// Test runs of the ledger per model fingerprint (lines that do not parse are skipped).
std::map<std::string, int> ReadTestLedger(const std::filesystem::path& dataset) {
  std::map<std::string, int> runs;
  std::ifstream in(dataset / kTestLedger);
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.contains("model_fingerprint") && j["model_fingerprint"].is_string()) {
      ++runs[j["model_fingerprint"].get<std::string>()];
    }
  }
  return runs;
}

Status AppendTestLedger(const std::filesystem::path& dataset, const nlohmann::json& entry) {
  std::ofstream out(dataset / kTestLedger, std::ios::app | std::ios::binary);
  out << entry.dump() << "\n";
  out.flush();
  if (!out) return IoError("cannot append to {}", (dataset / kTestLedger).string());
  return Status::Ok();
}

// The split discipline: test only with --final; returns the model's test runs so far.
StatusOr<int> CheckSplitDiscipline(const EvalArgs& args, const std::string& fingerprint) {
  if (args.split == "test" && !args.final_run) {
    return FailedPrecondition(
        "the test split is for the final run of a model: tune on --split val, then run test "
        "once with --final (each --final run is recorded in {}/{})",
        args.dataset, kTestLedger);
  }
  if (args.final_run && args.split != "test") {
    return InvalidArgument("--final is for --split test (this run is on {})", args.split);
  }
  const auto runs = ReadTestLedger(args.dataset);
  const auto it = runs.find(fingerprint);
  return it == runs.end() ? 0 : it->second;
}

Status RunEval(const EvalArgs& args) {
  SGALIGN_ASSIGN_OR_RETURN(const std::vector<const EvalTask*> tasks, ParseTasks(args.tasks));
  EvalContext context;
  context.args = &args;
  SGALIGN_ASSIGN_OR_RETURN(context.sets, ParseSets(args.sets));
  SGALIGN_ASSIGN_OR_RETURN(context.settings, ParseSettings(args.settings));
  SGALIGN_ASSIGN_OR_RETURN(const std::string fingerprint, ModelFingerprint(args.model_path));
  SGALIGN_ASSIGN_OR_RETURN(const int earlier_test_runs, CheckSplitDiscipline(args, fingerprint));
  SGALIGN_RETURN_IF_ERROR(LoadModel(args, &context));
  if (!args.notes_path.empty() && !std::filesystem::exists(args.notes_path)) {
    return NotFound("--notes {}: no such file", args.notes_path);
  }

  nlohmann::json report;
  report["meta"] = MetaJson(args, context);
  report["meta"]["model_fingerprint"] = fingerprint;
  report["meta"]["final"] = args.final_run;
  // Counting this run: a report of the test split says how often test has been looked at.
  report["meta"]["test_runs_of_model"] = earlier_test_runs + (args.final_run ? 1 : 0);
  if (args.final_run) {
    // Recorded before the figures exist: a run that is stopped half-way has still seen test.
    SGALIGN_RETURN_IF_ERROR(
        AppendTestLedger(args.dataset, {{"model_fingerprint", fingerprint},
                                        {"model", args.model_path},
                                        {"refinement_model", args.refine_model_path},
                                        {"tasks", args.tasks},
                                        {"command", args.command_line},
                                        {"date", Today()}}));
  }
  std::vector<ReportSectionRenderer> renderers;
  for (const EvalTask* task : tasks) {
    SGALIGN_RETURN_IF_ERROR(task->run(context, &report));
    renderers.push_back(task->render);
  }

  if (!args.json_path.empty()) {
    SGALIGN_RETURN_IF_ERROR(WriteText(args.json_path, report.dump(2) + "\n"));
  }
  std::string markdown = RenderReportMarkdown(report, renderers);
  if (!args.notes_path.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(const std::string notes,
                             ReadFileBytes(args.notes_path, std::uintmax_t{1} << 24));
    markdown += notes;
  }
  if (!args.markdown_path.empty()) SGALIGN_RETURN_IF_ERROR(WriteText(args.markdown_path, markdown));
  if (args.markdown_path.empty() && args.json_path.empty()) std::cout << markdown;
  return Status::Ok();
}

// --- sgalign tune ------------------------------------------------------------------------------
//
// The pipeline's matching and overlap thresholds chosen on the validation split, through the
// same evaluation as the report (EvaluateNodeMatching, EvaluateGeometry's pipeline Align), each
// with the criterion the parameter serves. A coordinate search with a noise-aware rule:
//  - a pass evaluates every parameter's grid with every other parameter at the current point;
//  - a parameter moves only to a value whose gain over the current one is significant: the
//    lower end of the 95 % interval of the difference, by a paired bootstrap over the
//    validation rooms (GroupedSums::DifferenceBootstrap95), is above 0; among those, the one
//    with the best criterion;
//  - passes repeat from the moved point until no parameter moves (a fixed point of the rule).
// The search starts from the values shipped before any tuning on validation (--start prior),
// so that the shipped values are reproduced, not assumed; --start shipped checks that the
// shipped values are a fixed point.

struct TuneArgs {
  std::string dataset;
  std::string model_path;
  std::string vocab_path;
  std::string json_path;
  std::string markdown_path;
  int threads = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  int overlap_pairs = 200;  // overlapping (and as many non-overlapping) pairs of the overlap grid
  int registration_pairs = 0;  // overlapping pairs of the registration grids (0 = every one)
  int max_passes = 4;
  std::string start = "prior";
  std::vector<std::string> parameters = {
      "min_similarity",    "consistency_threshold", "consistency_size_factor",
      "consistency_bonus", "verify_threshold",      "verify_candidates",
      "min_coverage",      "overlap_threshold"};
  // The world-frame model of the pose search (the shipped pair's when the model is the shipped
  // pose-invariant one and this is empty); the pose-search parameters need it or a world-frame
  // main model.
  std::string refine_model_path;
  std::string command_line;
};

// The tuned parameters, in the order of the report, with their grids and criteria.
// Where a parameter's criterion is read: the node-matching evaluation's assignment variants
// (F1) or verified-ranking variants (MRR), keyed `variant` + value; the overlap decisions on
// the pipeline's verified Align; or the pipeline's own ranking (its pose search) with the
// search's setting changed, in the moved setting (in the same frame the identity is a start,
// and the search's settings barely matter there), pooled over the ground-truth graphs and the
// predicted ones: on ground truth alone the ranking is at its ceiling (MRR 0.9996), where no
// setting can show a gain, and predicted graphs are what a robot's scene graphs are like.
// The registration's settings are judged on the pipeline's own Register (the service's), every
// overlapping validation pair (overlap >= 10 %) in both frame settings, by the F1 of its answer:
// precision = correct fits / fits returned, recall = correct fits / pairs, correct = RMSE
// below 0.2 m (RR's). RR alone would favour accepting every fit, however poor. The final fit's
// ICP and samples change how close a fit comes, by centimetres, rarely whether it is within
// 0.2 m: they are judged on the same fits by a soft F1, each correct fit counting
// 1 - RMSE / 0.2 m rather than 1.
enum class TuneSource {
  kAssignment,
  kVerifiedRanking,
  kOverlap,
  kPoseSearch,
  kRegistration,
  kPoseFit
};
constexpr const char* kPoseSearchCriterion =
    "MRR of the pipeline's ranking, moved, ground-truth and predicted graphs";
constexpr const char* kRegistrationCriterion =
    "F1 of Register's fits (correct: RMSE < 0.2 m), both frame settings";
constexpr const char* kPoseFitCriterion =
    "soft F1 of Register's fits (a correct one counts 1 - RMSE / 0.2 m), both frame settings";

struct TuneParameterSpec {
  const char* name;       // the AlignOptions field
  const char* criterion;  // what the grid maximises, on validation
  std::vector<float> grid;
  TuneSource source;
  const char* variant = "";  // the evaluation's variant key before the value
  bool integer = false;      // the value is a count (the key spells it without decimals)
};

const std::vector<TuneParameterSpec>& TuneParameterSpecs() {
  static const std::vector<TuneParameterSpec> specs = {
      {"min_similarity",
       "F1 of the verified Hungarian assignment",
       {0.3F, 0.4F, 0.5F, 0.6F, 0.7F, 0.8F},
       TuneSource::kAssignment,
       "verified/hungarian/"},
      {"consistency_threshold",
       "MRR of the verified ranking",
       {0.2F, 0.3F, 0.45F, 0.6F},
       TuneSource::kVerifiedRanking,
       "verified_r"},
      {"consistency_size_factor",
       "MRR of the verified ranking",
       {0.F, 1.F, 2.F, 3.F},
       TuneSource::kVerifiedRanking,
       "verified_f"},
      {"consistency_bonus",
       "MRR of the verified ranking",
       {0.F, 0.05F, 0.1F, 0.2F, 0.4F},
       TuneSource::kVerifiedRanking,
       "verified_b"},
      {"verify_threshold",
       "MRR of the verified ranking",
       {0.2F, 0.3F, 0.45F, 0.6F},
       TuneSource::kVerifiedRanking,
       "verified_v"},
      {"verify_candidates",
       "MRR of the verified ranking",
       {3.F, 5.F, 8.F},
       TuneSource::kVerifiedRanking,
       "verified_c",
       true},
      {"min_coverage",
       "F1 of the verified overlap decision",
       {0.1F, 0.2F, 0.3F, 0.4F, 0.5F, 0.6F},
       TuneSource::kOverlap},
      {"overlap_threshold",
       "F1 of the score decision (xi, without verification)",
       {0.2F, 0.3F, 0.4F, 0.5F, 0.6F, 0.7F, 0.8F},
       TuneSource::kOverlap},
      {"hypotheses",
       kPoseSearchCriterion,
       {1.F, 2.F, 3.F},
       TuneSource::kPoseSearch,
       "",
       true},
      {"coarse_distance",
       kPoseSearchCriterion,
       {0.25F, 0.4F, 0.6F},
       TuneSource::kPoseSearch},
      {"fine_distance",
       kPoseSearchCriterion,
       {0.04F, 0.06F, 0.09F},
       TuneSource::kPoseSearch},
      {"points_per_object",
       kPoseSearchCriterion,
       {16.F, 32.F, 64.F},
       TuneSource::kPoseSearch,
       "",
       true},
      {"max_tilt",
       kPoseSearchCriterion,
       {0.F, 0.05F, 0.1F},
       TuneSource::kPoseSearch},
      {"yaw_steps",
       kPoseSearchCriterion,
       {12.F, 24.F, 36.F, 48.F},
       TuneSource::kPoseSearch,
       "",
       true},
      {"screening_stride",
       kPoseSearchCriterion,
       {1.F, 2.F, 4.F, 8.F},
       TuneSource::kPoseSearch,
       "",
       true},
      {"min_fitness",
       kRegistrationCriterion,
       {0.1F, 0.2F, 0.3F, 0.4F, 0.5F},
       TuneSource::kRegistration},
      {"inlier_threshold",
       kRegistrationCriterion,
       {0.02F, 0.03F, 0.05F},
       TuneSource::kRegistration},
      {"min_consistent",
       kRegistrationCriterion,
       {2.F, 3.F, 4.F, 5.F},
       TuneSource::kRegistration,
       "",
       true},
      {"top_k",
       kRegistrationCriterion,
       {1.F, 2.F, 3.F},
       TuneSource::kRegistration,
       "",
       true},
      // The final fit's object ICP and its points per object (RegisterOptions::fit_*).
      {"fit_coarse_distance",
       kPoseFitCriterion,
       {0.1F, 0.15F, 0.25F},
       TuneSource::kPoseFit},
      {"fit_fine_distance",
       kPoseFitCriterion,
       {0.02F, 0.03F, 0.04F, 0.06F},
       TuneSource::kPoseFit},
      {"fit_iterations",
       kPoseFitCriterion,
       {5.F, 10.F, 20.F},
       TuneSource::kPoseFit,
       "",
       true},
      {"fit_max_tilt",
       kPoseFitCriterion,
       {0.F, 0.05F, 0.1F, 0.2F},
       TuneSource::kPoseFit},
      // The points per object end where Register would leave its time budget: more points are
      // always a little more accurate (512 / 2,048 gain 0.009 soft F1 on validation) and cost
      // their number in every ICP step (8-10 ms a pair more; docs/geometry-notes.md).
      {"fit_source_samples",
       kPoseFitCriterion,
       {64.F, 128.F, 256.F},
       TuneSource::kPoseFit,
       "",
       true},
      {"fit_reference_samples",
       kPoseFitCriterion,
       {256.F, 512.F, 1024.F},
       TuneSource::kPoseFit,
       "",
       true},
  };
  return specs;
}

using TunePoint = std::map<std::string, float>;  // parameter -> value

TunePoint ShippedThresholds(const std::string& variant);
TunePoint PriorThresholds(const std::string& variant);

// The pose search's fields as a point's entries, and back.
void AddPoseSearch(const PoseSearchConfig& c, TunePoint* p) {
  (*p)["hypotheses"] = static_cast<float>(c.hypotheses);
  (*p)["coarse_distance"] = c.coarse_distance;
  (*p)["fine_distance"] = c.fine_distance;
  (*p)["points_per_object"] = static_cast<float>(c.points_per_object);
  (*p)["max_tilt"] = c.max_tilt;
  (*p)["yaw_steps"] = static_cast<float>(c.yaw_steps);
  (*p)["screening_stride"] = static_cast<float>(c.screening_stride);
}

PoseSearchConfig PoseSearchAt(const TunePoint& p) {
  PoseSearchConfig c;
  c.hypotheses = static_cast<int>(std::lround(p.at("hypotheses")));
  c.coarse_distance = p.at("coarse_distance");
  c.fine_distance = p.at("fine_distance");
  c.points_per_object = static_cast<int>(std::lround(p.at("points_per_object")));
  c.max_tilt = p.at("max_tilt");
  c.yaw_steps = static_cast<int>(std::lround(p.at("yaw_steps")));
  c.screening_stride = static_cast<int>(std::lround(p.at("screening_stride")));
  return c;
}

// The final fit's settings as a point's entries, and back onto an evaluation's config.
void AddPoseFit(const RegisterOptions& r, TunePoint* p) {
  (*p)["fit_coarse_distance"] = r.fit_icp.distances.front();
  (*p)["fit_fine_distance"] = r.fit_icp.distances.back();
  (*p)["fit_iterations"] = static_cast<float>(r.fit_icp.iterations);
  (*p)["fit_max_tilt"] = r.fit_icp.max_tilt;
  (*p)["fit_source_samples"] = static_cast<float>(r.fit_source_samples);
  (*p)["fit_reference_samples"] = static_cast<float>(r.fit_reference_samples);
}

void PoseFitAt(const TunePoint& p, GeometryEvalConfig* g) {
  g->fit_icp.distances = {p.at("fit_coarse_distance"), p.at("fit_fine_distance")};
  g->fit_icp.iterations = static_cast<int>(std::lround(p.at("fit_iterations")));
  g->fit_icp.max_tilt = p.at("fit_max_tilt");
  g->fit_source_samples = static_cast<std::size_t>(std::lround(p.at("fit_source_samples")));
  g->fit_reference_samples = static_cast<std::size_t>(std::lround(p.at("fit_reference_samples")));
}

// The shipped values: AlignOptions' defaults, and the model's own similarity floor.
TunePoint ShippedPoint(const std::string& variant) {
  TunePoint p = ShippedThresholds(variant);
  AddPoseSearch(PoseSearchConfig{}, &p);
  AddPoseFit(RegisterOptions{}, &p);
  return p;
}

TunePoint ShippedThresholds(const std::string& variant) {
  const AlignOptions o;
  const RegisterOptions r;
  return {{"min_similarity", DefaultMinSimilarity(variant)},
          {"min_fitness", r.min_fitness},
          {"inlier_threshold", r.inlier_threshold},
          {"min_consistent", static_cast<float>(o.min_consistent)},
          {"top_k", static_cast<float>(o.top_k)},
          {"consistency_threshold", o.consistency_threshold},
          {"consistency_size_factor", o.consistency_size_factor},
          {"consistency_bonus", o.consistency_bonus},
          {"verify_threshold", o.verify_threshold},
          {"verify_candidates", static_cast<float>(o.verify_candidates)},
          {"min_coverage", o.min_coverage},
          {"overlap_threshold", o.overlap_threshold}};
}

// The values shipped before any of them was chosen on validation (the start of the search):
// the pose search's are the ones it was written with.
TunePoint PriorPoint(const std::string& variant) {
  TunePoint p = PriorThresholds(variant);
  PoseSearchConfig written;
  written.hypotheses = 2;
  written.coarse_distance = 0.4F;
  written.fine_distance = 0.06F;
  written.points_per_object = 32;
  written.max_tilt = 0.1F;
  written.yaw_steps = 12;  // the 30-degree grid it was written with
  written.screening_stride = 1;
  AddPoseSearch(written, &p);
  // The final fit's were chosen on validation with geometry_pair_timing before this command
  // had them (docs/geometry-notes.md, "Registration's speed"): its start is those values.
  RegisterOptions before;
  before.fit_icp = {{0.15F, 0.06F}, 10, 0.1F};
  before.fit_source_samples = 256;
  before.fit_reference_samples = 1024;
  AddPoseFit(before, &p);
  return p;
}

TunePoint PriorThresholds(const std::string& variant) {
  // The graph-only model starts where the pose-invariant one did (its inputs are a subset).
  // The registration's were written with the values shipped today (never tuned before).
  return {{"min_similarity", variant == model::kModelVariant ? 0.4F : 0.6F},
          {"min_fitness", 0.2F},
          {"inlier_threshold", 0.03F},
          {"min_consistent", 3.F},
          {"top_k", 2.F},
          {"consistency_threshold", 0.3F},
          {"consistency_size_factor", 2.F},
          {"consistency_bonus", 0.1F},
          {"verify_threshold", 0.3F},
          {"verify_candidates", 5.F},
          {"min_coverage", 0.4F},
          {"overlap_threshold", 0.4F}};
}

AlignOptions OptionsAt(const TunePoint& p) {
  AlignOptions o;
  o.min_similarity = p.at("min_similarity");
  o.consistency_threshold = p.at("consistency_threshold");
  o.consistency_size_factor = p.at("consistency_size_factor");
  o.consistency_bonus = p.at("consistency_bonus");
  o.verify_threshold = p.at("verify_threshold");
  o.verify_candidates = static_cast<int>(std::lround(p.at("verify_candidates")));
  o.min_coverage = p.at("min_coverage");
  o.overlap_threshold = p.at("overlap_threshold");
  o.min_consistent = static_cast<int>(std::lround(p.at("min_consistent")));
  o.top_k = static_cast<int>(std::lround(p.at("top_k")));
  return o;
}

// One grid value: its criterion pooled over the validation pairs, and the same by room.
struct GridValue {
  float value = 0.F;
  GroupedSums by_room;
  double criterion = 0.0;
  Interval gain_ci{};  // of criterion - the current value's, paired by room
};

struct TunedParameter {
  std::string name;
  std::string criterion;
  float current = 0.F;  // the point this pass started from
  std::vector<GridValue> grid;
  float chosen = 0.F;
};

// The rule: the best of the values whose gain over the current one is significant, else the
// current one.
void ChooseOnGrid(TunedParameter* t) {
  const auto current = std::find_if(t->grid.begin(), t->grid.end(), [&](const GridValue& g) {
    return std::abs(g.value - t->current) < 1e-6F;
  });
  t->chosen = t->current;
  if (current == t->grid.end()) return;
  double best = current->criterion;
  for (GridValue& g : t->grid) {
    g.gain_ci = g.by_room.DifferenceBootstrap95(current->by_room);
    if (&g == &*current) continue;
    if (g.gain_ci[0] > 0.0 && g.criterion > best) {
      best = g.criterion;
      t->chosen = g.value;
    }
  }
}

// The grid of `spec` around the point, with the point's own value on it.
std::vector<float> GridAround(const TuneParameterSpec& spec, const TunePoint& point) {
  std::vector<float> grid = spec.grid;
  const float at = point.at(spec.name);
  if (std::none_of(grid.begin(), grid.end(), [&](float v) { return std::abs(v - at) < 1e-6F; })) {
    grid.push_back(at);
    std::sort(grid.begin(), grid.end());
  }
  return grid;
}

// Pools the by-room sums of one variant over the frame settings' cells.
template <typename Find>
GroupedSums PooledOverCells(const std::vector<NodeMatchingCell>& cells, Find find) {
  GroupedSums pooled;
  for (const NodeMatchingCell& c : cells) {
    if (const GroupedSums* g = find(c)) pooled.Merge(*g);
  }
  return pooled;
}

// The pipeline the service would run with the pose search at `pose_search`: the pair of models
// of the tuning, its feature cache large enough for the whole validation split.
StatusOr<std::unique_ptr<AlignmentPipeline>> TunePipeline(const TuneArgs& args,
                                                          const EvalContext& context,
                                                          const PoseSearchConfig& pose_search) {
  PipelineConfig pc;
  pc.model_path = args.model_path;
  pc.vocabulary_path = args.vocab_path;
  pc.refinement_model_path = context.args->refine_model_path;
  pc.pose_search = pose_search;
  pc.precision = context.args->precision;
  pc.feature_cache_entries = 8192;
  return CreateAlignmentPipeline(pc);
}

// One pass: every wanted parameter's grid at `point`.
StatusOr<std::vector<TunedParameter>> TunePass(const TuneArgs& args, const EvalContext& context,
                                               const TunePoint& point) {
  const auto wants = [&](const std::string& name) {
    return std::find(args.parameters.begin(), args.parameters.end(), name) != args.parameters.end();
  };
  std::map<std::string, std::vector<float>> grids;
  for (const TuneParameterSpec& spec : TuneParameterSpecs()) {
    if (wants(spec.name)) grids[spec.name] = GridAround(spec, point);
  }
  const auto grid_of = [&](const char* name) {
    const auto it = grids.find(name);
    return it == grids.end() ? std::vector<float>{} : it->second;
  };
  const AlignOptions options = OptionsAt(point);
  std::vector<TunedParameter> tuned;
  const auto add = [&](const TuneParameterSpec& spec, std::vector<GridValue> values) {
    TunedParameter t{spec.name, spec.criterion, point.at(spec.name), std::move(values), 0.F};
    for (GridValue& g : t.grid) g.criterion = g.by_room.Ratio();
    ChooseOnGrid(&t);
    tuned.push_back(std::move(t));
  };
  // Every wanted parameter of `source`, each grid value judged by `criterion_at` at the point
  // with that one value changed.
  const auto add_grids =
      [&](TuneSource source,
          const std::function<StatusOr<GroupedSums>(const TunePoint&)>& criterion_at) -> Status {
    for (const TuneParameterSpec& spec : TuneParameterSpecs()) {
      if (!grids.count(spec.name) || spec.source != source) continue;
      std::vector<GridValue> values;
      for (float v : grids[spec.name]) {
        TunePoint at = point;
        at[spec.name] = v;
        GridValue g;
        g.value = v;
        SGALIGN_ASSIGN_OR_RETURN(g.by_room, criterion_at(at));
        values.push_back(std::move(g));
      }
      add(spec, std::move(values));
    }
    return Status::Ok();
  };

  const auto wants_from = [&](TuneSource source) {
    return std::any_of(TuneParameterSpecs().begin(), TuneParameterSpecs().end(),
                       [&](const TuneParameterSpec& spec) {
                         return spec.source == source && grids.count(spec.name) > 0;
                       });
  };
  if (wants_from(TuneSource::kAssignment) || wants_from(TuneSource::kVerifiedRanking)) {
    NodeMatchingEvalConfig config;
    config.split = "val";
    config.sets = {GraphSet::kGroundTruth};
    config.settings = {FrameSetting::kSameFrame, FrameSetting::kMoved};
    config.modality_sets = {model::Modalities::All()};
    config.threads = args.threads;
    SGALIGN_ASSIGN_OR_RETURN(config.verification, MatchVerificationConfigFromOptions(options));
    config.verification.min_similarity = point.at("min_similarity");
    config.assignment_thresholds = grid_of("min_similarity");
    config.consistency_thresholds = grid_of("consistency_threshold");
    config.size_factors = grid_of("consistency_size_factor");
    config.consistency_bonuses = grid_of("consistency_bonus");
    config.verify_thresholds = grid_of("verify_threshold");
    for (float v : grid_of("verify_candidates")) {
      config.verify_candidate_counts.push_back(static_cast<int>(std::lround(v)));
    }
    std::cerr << "tune: node matching on the validation split\n";
    EvaluatedModel model_only = context.evaluated;  // the model's own variants: no pose search
    model_only.pipeline = nullptr;
    SGALIGN_ASSIGN_OR_RETURN(const std::vector<NodeMatchingCell> cells,
                             EvaluateNodeMatching(args.dataset, model_only, config));
    for (const TuneParameterSpec& spec : TuneParameterSpecs()) {
      if (!grids.count(spec.name) || spec.source == TuneSource::kOverlap) continue;
      std::vector<GridValue> values;
      for (float v : grids[spec.name]) {
        const std::string key = spec.variant + (spec.integer ? std::to_string(std::lround(v))
                                                             : fmt::format("{:.2f}", v));
        GridValue g;
        g.value = v;
        g.by_room = PooledOverCells(cells, [&](const NodeMatchingCell& c) -> const GroupedSums* {
          if (spec.source == TuneSource::kAssignment) {
            const auto it = c.assignment_variants.find(key);
            return it == c.assignment_variants.end() ? nullptr : &it->second.f1_by_room;
          }
          const auto it = c.verified_variants.find(key);
          return it == c.verified_variants.end() ? nullptr : &it->second.rr_by_room;
        });
        values.push_back(std::move(g));
      }
      add(spec, std::move(values));
    }
  }

  // The pose search's settings: the pipeline's own ranking with one setting changed, each grid
  // value a pipeline of its own; one evaluation per distinct setting.
  if (wants_from(TuneSource::kPoseSearch)) {
    std::map<std::vector<float>, GroupedSums> evaluated;
    const auto rr_at = [&](const PoseSearchConfig& ps) -> StatusOr<GroupedSums> {
      const std::vector<float> key = {static_cast<float>(ps.hypotheses),
                                      ps.coarse_distance,
                                      ps.fine_distance,
                                      static_cast<float>(ps.points_per_object),
                                      ps.max_tilt,
                                      static_cast<float>(ps.yaw_steps),
                                      static_cast<float>(ps.screening_stride)};
      if (auto it = evaluated.find(key); it != evaluated.end()) return it->second;
      SGALIGN_ASSIGN_OR_RETURN(auto pipeline, TunePipeline(args, context, ps));
      NodeMatchingEvalConfig config;
      config.split = "val";
      config.sets = {GraphSet::kGroundTruth, GraphSet::kPredicted};
      config.settings = {FrameSetting::kMoved};
      config.modality_sets = {model::Modalities::All()};
      config.threads = args.threads;
      config.assignment_thresholds = {};
      SGALIGN_ASSIGN_OR_RETURN(config.verification, MatchVerificationConfigFromOptions(options));
      config.verification.min_similarity = point.at("min_similarity");
      config.align = options;
      EvaluatedModel with_pipeline = context.evaluated;
      with_pipeline.pipeline = pipeline.get();
      std::cerr << "tune: the pipeline's ranking on the validation split\n";
      SGALIGN_ASSIGN_OR_RETURN(const std::vector<NodeMatchingCell> cells,
                               EvaluateNodeMatching(args.dataset, with_pipeline, config));
      GroupedSums rr = PooledOverCells(cells, [](const NodeMatchingCell& c) -> const GroupedSums* {
        return &c.refined.rr_by_room;
      });
      evaluated.emplace(key, rr);
      return rr;
    };
    SGALIGN_RETURN_IF_ERROR(add_grids(TuneSource::kPoseSearch, [&](const TunePoint& at) {
      return rr_at(PoseSearchAt(at));
    }));
  }

  // The registration's settings: the pipeline's Register on every overlapping validation pair,
  // one evaluation per distinct setting of the others; min_fitness is applied afterwards to
  // each fit's recorded fitness (the evaluation keeps every fit, min_fitness 0), which gives
  // the answer Register would give at that threshold.
  if (wants_from(TuneSource::kRegistration) || wants_from(TuneSource::kPoseFit)) {
    std::map<TunePoint, std::vector<RegistrationRecord>> evaluated;
    const auto records_at = [&](TunePoint at) -> StatusOr<const std::vector<RegistrationRecord>*> {
      at.erase("min_fitness");
      if (auto it = evaluated.find(at); it != evaluated.end()) return &it->second;
      SGALIGN_ASSIGN_OR_RETURN(auto pipeline, TunePipeline(args, context, PoseSearchAt(at)));
      GeometryEvalConfig geometry;
      geometry.split = "val";
      geometry.overlap_check = false;
      geometry.registration = true;
      geometry.mosaicking = false;
      geometry.full_cloud_baseline = false;
      geometry.top_k = {};
      geometry.anchors = false;
      geometry.verified = true;
      geometry.verified_align = OptionsAt(at);
      geometry.registration_config.ransac.inlier_threshold = at.at("inlier_threshold");
      geometry.min_fitness = 0.F;
      PoseFitAt(at, &geometry);
      geometry.max_pairs = args.registration_pairs;
      geometry.threads = args.threads;
      std::cerr << "tune: the pipeline's registration on the validation split\n";
      SGALIGN_ASSIGN_OR_RETURN(GeometryEvalResult result,
                               EvaluateGeometry(args.dataset, *pipeline, geometry));
      return &evaluated.emplace(at, std::move(result.registration)).first->second;
    };
    // F1 by room: 2 correct / (fits returned + pairs), each pair's fit kept when its fitness
    // reaches min_fitness.
    // `credit`: what a kept, correct fit counts (1 for the F1, 1 - RMSE / 0.2 m for the soft F1).
    const auto f1_with = [&](double (*credit)(const RegistrationRecord&)) {
      return [&, credit](const TunePoint& at) -> StatusOr<GroupedSums> {
        SGALIGN_ASSIGN_OR_RETURN(const std::vector<RegistrationRecord>* records, records_at(at));
        const float min_fitness = at.at("min_fitness");
        GroupedSums f1;
        for (const RegistrationRecord& r : *records) {
          if (r.method != "verified") continue;
          const bool kept = r.success && r.fitness >= min_fitness;
          f1.Add(r.room, kept && r.metrics.registered ? 2.0 * credit(r) : 0.0,
                 (kept ? 1.0 : 0.0) + 1.0);
        }
        return f1;
      };
    };
    SGALIGN_RETURN_IF_ERROR(add_grids(TuneSource::kRegistration,
                                      f1_with([](const RegistrationRecord&) { return 1.0; })));
    SGALIGN_RETURN_IF_ERROR(add_grids(TuneSource::kPoseFit, f1_with([](const RegistrationRecord& r) {
                                        return 1.0 - r.metrics.rmse / kRegistrationRecallRmse;
                                      })));
  }

  // The overlap decisions, on the pipeline's verified Align of validation pairs at the point.
  if (wants_from(TuneSource::kOverlap)) {
    GeometryEvalConfig geometry;
    geometry.split = "val";
    geometry.overlap_check = true;
    geometry.registration = false;
    geometry.mosaicking = false;
    geometry.full_cloud_baseline = false;
    geometry.max_pairs = args.overlap_pairs;
    geometry.threads = args.threads;
    geometry.verified_align = options;
    PipelineConfig pipeline_config;
    pipeline_config.model_path = args.model_path;
    pipeline_config.vocabulary_path = args.vocab_path;
    pipeline_config.precision = context.args->precision;
    pipeline_config.feature_cache_entries = 0;
    SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pipeline_config));
    std::cerr << "tune: overlap check on the validation split\n";
    SGALIGN_ASSIGN_OR_RETURN(const GeometryEvalResult result,
                             EvaluateGeometry(args.dataset, *pipeline, geometry));
    // F1 by room: 2 TP / (2 TP + FP + FN) of each room's pairs.
    const auto decided_f1 = [&](auto decide) {
      GroupedSums f1;
      for (const OverlapRecord& r : result.overlap) {
        const bool yes = decide(r);
        const double tp = yes && r.overlapping ? 1.0 : 0.0;
        const double errors = yes != r.overlapping ? 1.0 : 0.0;
        f1.Add(r.room, 2.0 * tp, 2.0 * tp + errors);
      }
      return f1;
    };
    for (const TuneParameterSpec& spec : TuneParameterSpecs()) {
      const std::string name = spec.name;
      if (!grids.count(name) || spec.source != TuneSource::kOverlap) continue;
      std::vector<GridValue> values;
      for (float v : grids[name]) {
        GridValue g;
        g.value = v;
        g.by_room = name == "min_coverage"
                        ? decided_f1([&](const OverlapRecord& r) {
                            return r.verified && r.consistent_assigned >= options.min_consistent &&
                                   r.coverage > v;
                          })
                        : decided_f1([&](const OverlapRecord& r) { return r.xi > v; });
        values.push_back(std::move(g));
      }
      add(spec, std::move(values));
    }
  }
  return tuned;
}

std::string PassMarkdown(int pass, const std::vector<TunedParameter>& tuned) {
  std::string md = fmt::format(
      "### Pass {}\n\n"
      "| parameter | criterion on val | grid (value: criterion [95 % interval of the gain]) | "
      "from | chosen |\n|---|---|---|---|---|\n",
      pass);
  for (const TunedParameter& t : tuned) {
    std::string cells;
    for (const GridValue& g : t.grid) {
      cells += fmt::format("{}{:.2f}: {:.4f}", cells.empty() ? "" : ", ", g.value, g.criterion);
      if (std::abs(g.value - t.current) > 1e-6F) {
        cells += fmt::format(" [{:+.4f}, {:+.4f}]", g.gain_ci[0], g.gain_ci[1]);
      }
    }
    const bool moved = std::abs(t.chosen - t.current) > 1e-6F;
    const bool edge = !t.grid.empty() && (std::abs(t.chosen - t.grid.front().value) < 1e-6F ||
                                          std::abs(t.chosen - t.grid.back().value) < 1e-6F);
    md += fmt::format("| {} | {} | {} | {:.2f} | {:.2f}{} |\n", t.name, t.criterion, cells,
                      t.current, t.chosen, moved && edge ? " (the grid's end)" : "");
  }
  return md + "\n";
}

nlohmann::json PassJson(const std::vector<TunedParameter>& tuned) {
  nlohmann::json j = nlohmann::json::object();
  for (const TunedParameter& t : tuned) {
    nlohmann::json grid = nlohmann::json::object();
    for (const GridValue& g : t.grid) {
      grid[fmt::format("{:.2f}", g.value)] = {
          {"criterion", g.criterion}, {"gain_ci", g.gain_ci}, {"rooms", g.by_room.groups()}};
    }
    j[t.name] = {
        {"criterion", t.criterion}, {"from", t.current}, {"chosen", t.chosen}, {"grid", grid}};
  }
  return j;
}

Status RunTune(const TuneArgs& args) {
  EvalArgs eval_args;
  eval_args.dataset = args.dataset;
  eval_args.model_path = args.model_path;
  eval_args.vocab_path = args.vocab_path;
  eval_args.refine_model_path = args.refine_model_path;
  const auto wants_pose_search =
      std::any_of(args.parameters.begin(), args.parameters.end(), [](const std::string& name) {
        return std::any_of(TuneParameterSpecs().begin(), TuneParameterSpecs().end(),
                           [&](const TuneParameterSpec& spec) {
                             return spec.name == name &&
                                    (spec.source == TuneSource::kPoseSearch ||
                                     spec.source == TuneSource::kRegistration ||
                                     spec.source == TuneSource::kPoseFit);
                           });
      });
  if (wants_pose_search && eval_args.refine_model_path.empty() &&
      std::filesystem::path(args.model_path).filename() == model::kShippedInvariantModelFile) {
    // The shipped pair, as the service pairs them.
    eval_args.refine_model_path =
        (std::filesystem::path(args.model_path).parent_path() / model::kShippedWorldModelFile)
            .string();
  }
  EvalContext context;
  context.args = &eval_args;
  SGALIGN_RETURN_IF_ERROR(LoadModel(eval_args, &context));
  SGALIGN_ASSIGN_OR_RETURN(const std::string fingerprint, ModelFingerprint(args.model_path));
  const std::string variant = context.model->info().variant;
  const TunePoint shipped = ShippedPoint(variant);
  // The parameters this run chooses start from --start; the others stay at the shipped values.
  TunePoint point = shipped;
  if (args.start == "prior") {
    const TunePoint prior = PriorPoint(variant);
    for (const std::string& name : args.parameters) point[name] = prior.at(name);
  }

  nlohmann::json out = {{"command", args.command_line},
                        {"dataset", args.dataset},
                        {"split", "val"},
                        {"model", args.model_path},
                        {"model_variant", variant},
                        {"model_fingerprint", fingerprint},
                        {"machine", MachineDescription()},
                        {"date", Today()},
                        {"start", args.start},
                        {"rule",
                         "move only to a value whose gain over the current one has a 95 % "
                         "interval (paired bootstrap by validation room) above 0; the best such; "
                         "repeat until no parameter moves"}};
  std::string md = fmt::format(
      "## sgalign tune: {} on the validation split\n\nStart: the {} values. Rule: a parameter "
      "moves only to a value whose gain has a 95 % interval (paired bootstrap over the "
      "validation rooms) above 0, the best such value; passes repeat until none moves.\n\n",
      variant, args.start == "shipped" ? "shipped" : "before-tuning (prior)");
  bool converged = false;
  int passes = 0;
  for (int pass = 1; pass <= args.max_passes; ++pass) {
    std::cerr << fmt::format("tune: pass {}\n", pass);
    SGALIGN_ASSIGN_OR_RETURN(const std::vector<TunedParameter> tuned,
                             TunePass(args, context, point));
    passes = pass;
    md += PassMarkdown(pass, tuned);
    out["passes"].push_back(PassJson(tuned));
    bool moved = false;
    for (const TunedParameter& t : tuned) {
      if (std::abs(t.chosen - t.current) > 1e-6F) moved = true;
      point[t.name] = t.chosen;
    }
    if (!moved) {
      converged = true;
      break;
    }
  }

  bool reproduces = converged;
  md += "### Result\n\n| parameter | chosen (fixed point) | shipped |\n|---|---|---|\n";
  for (const std::string& name : args.parameters) {
    const bool same = std::abs(point.at(name) - shipped.at(name)) < 1e-6F;
    reproduces = reproduces && same;
    out["chosen"][name] = point.at(name);
    out["shipped"][name] = shipped.at(name);
    md += fmt::format("| {} | {:.2f} | {:.2f}{} |\n", name, point.at(name), shipped.at(name),
                      same ? "" : " (differs)");
  }
  out["passes_run"] = passes;
  out["converged"] = converged;
  out["reproduces_shipped"] = reproduces;
  md += fmt::format(
      "\n{} after {} pass{}. The shipped values are {}the ones chosen on "
      "validation.\n",
      converged ? "A fixed point" : "No fixed point", passes, passes == 1 ? "" : "es",
      reproduces ? "" : "NOT ");
  std::cout << md;
  if (!args.json_path.empty()) {
    SGALIGN_RETURN_IF_ERROR(WriteText(args.json_path, out.dump(2) + "\n"));
  }
  if (!args.markdown_path.empty()) SGALIGN_RETURN_IF_ERROR(WriteText(args.markdown_path, md));
  return Status::Ok();
}

}  // namespace

void AddTuneCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tune",
      "Choose the pipeline's matching and overlap thresholds on the validation split (never "
      "test) and say whether the shipped values are the chosen ones");
  cmd->add_option("dataset", args->dataset, "benchmark folder (sgalign generate)")->required();
  AddModelOptions(cmd, &args->model_path, &args->vocab_path);
  cmd->add_option("--json", args->json_path, "write every pass's grids and the choices as JSON");
  cmd->add_option("--markdown", args->markdown_path, "write the tables as markdown here");
  cmd->add_option("--overlap-pairs", args->overlap_pairs,
                  "overlapping pairs (and as many non-overlapping ones) of the overlap grids")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--registration-pairs", args->registration_pairs,
                  "overlapping pairs of the registration grids, a seeded sample (0 = every "
                  "overlapping validation pair with overlap >= 10 %)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--start", args->start,
                  "where the search starts: prior (the values before any tuning on validation) "
                  "or shipped (checks that the shipped values are a fixed point)")
      ->check(CLI::IsMember({"prior", "shipped"}))
      ->capture_default_str();
  cmd->add_option("--max-passes", args->max_passes, "passes before giving up on a fixed point")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  std::vector<std::string> names;
  for (const TuneParameterSpec& spec : TuneParameterSpecs()) names.emplace_back(spec.name);
  cmd->add_option("--parameters", args->parameters,
                  "what to choose: min_similarity (the model's own floor; the others are shared "
                  "by both models and chosen with the service's default model)")
      ->delimiter(',')
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  cmd->add_option("--refine-model", args->refine_model_path,
                  "world-frame model of the pose search (default with the shipped "
                  "sgalign-inv: the shipped sgaligner beside it, as the service pairs them)");
  cmd->add_option("--threads", args->threads, "worker threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->callback([args, exit_code] {
    args->command_line = Invocation();
    const Status s = RunTune(*args);
    if (!s.ok()) {
      std::cerr << "tune: " << s.ToString() << "\n";
      *exit_code = 1;
    }
  });
}

void AddEvalCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate a model on a benchmark split: the report of benchmark.md");
  cmd->add_option("dataset", args->dataset,
                  "benchmark folder (sgalign generate, or real data in that layout)")
      ->required();
  AddModelOptions(cmd, &args->model_path, &args->vocab_path);
  cmd->add_option("--tasks", args->tasks,
                  "report sections, in order: node_matching, geometry, mosaicking, changes, "
                  "localization")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--json", args->json_path, "write the report as JSON here");
  cmd->add_option("--markdown", args->markdown_path, "write the report as markdown here");
  cmd->add_option("--notes", args->notes_path,
                  "markdown file appended to the markdown report (observations on the figures)");
  cmd->add_option("--split", args->split, "split to evaluate (tune on val; test only with --final)")
      ->check(CLI::IsMember({"train", "val", "test"}))
      ->capture_default_str();
  cmd->add_flag("--final", args->final_run,
                "the final run of this model on the test split (recorded in "
                "DATASET/test-runs.jsonl; the report counts the runs)");
  cmd->add_option("--sets", args->sets,
                  "graph sets: gt, rel_removed, obj_removed, rel_obj_removed, wrong_labels, "
                  "wrong_labels_rels, predicted, or all (noise and predicted: val and test splits)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--settings", args->settings, "frame settings: same_frame, moved")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "worker threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option(
         "--geometry-pairs", args->geometry_pairs,
         "geometry task: evaluate a seeded sample of this many overlapping pairs (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--geometry-scans", args->geometry_scans,
                  "geometry task: mosaics of the first this many scans (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--consistency-variants", args->consistency_variants,
                  "node_matching task: also report verification with these consistency "
                  "thresholds (metres), e.g. 0.6,1.0")
      ->delimiter(',');
  cmd->add_option("--size-factor-variants", args->size_factor_variants,
                  "node_matching task: also report verification with these consistency size "
                  "factors, e.g. 0.5,1")
      ->delimiter(',');
  cmd->add_option("--bonus-variants", args->bonus_variants,
                  "node_matching task: also report the verified ranking with these consistency "
                  "bonuses (cosine units), e.g. 0,0.05,0.2")
      ->delimiter(',');
  cmd->add_option("--refine-model", args->refine_model_path,
                  "world-frame model (models/sgaligner.safetensors) whose similarities the "
                  "pose search of the pose-invariant model's verified pairs uses, as the "
                  "service pairs them (node_matching: the 'refined' entries are the pipeline's "
                  "Align; geometry: the pipeline's Register; same vocabulary)");
  cmd->add_option_function<std::string>(
      "--pose-search",
      [args](const std::string& spec) {
        auto parsed = ParsePoseSearchSpec(spec);
        if (!parsed.ok()) throw CLI::ValidationError("--pose-search", parsed.status().message());
        args->pose_search = *parsed;
      },
      "the pose search's settings where they differ from the shipped ones, "
      "FIELD=VALUE[:FIELD=VALUE...] (hypotheses, coarse_distance, fine_distance, "
      "points_per_object, max_tilt, yaw_steps, screening_stride), e.g. hypotheses=3; for comparisons on "
      "validation (sgalign tune chooses them)");
  cmd->add_option("--same-frame-shared", args->same_frame_shared,
                  "node_matching task: in the same-frame setting, tell the pipeline that the "
                  "scenes share a frame (AlignOptions::shared_frame: the identity is the pose "
                  "where the points bear it out); false measures the same-frame pairs as if moved "
                  "(true/false)")
      ->capture_default_str();
  cmd->add_flag("--moved-shared", args->moved_shared,
                "node_matching task, a diagnostic of the shared-frame rule: tell the pipeline "
                "that the moved setting's scenes share a frame too (false: every frame the rule "
                "takes there is a wrong one; JSON refined/shared_frame counts them)");
  cmd->add_option("--mosaic-scans", args->mosaic_scans,
                  "mosaicking task: the first this many scans of the split (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--mosaic-top-k", args->mosaic_screening.top_k,
                  "mosaicking task: screening partners per scene")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--mosaic-min-score", args->mosaic_screening.min_score,
                  "mosaicking task: and every pair with this screening score or more")
      ->capture_default_str();
  cmd->add_option("--mosaic-pose-graph", args->mosaic_pose_graph_model,
                  "mosaicking task: 4dof (yaw about gravity) or 6dof")
      ->check(CLI::IsMember({"4dof", "6dof"}))
      ->capture_default_str();
  cmd->add_option("--mosaic-max-residual-m", args->mosaic_pose_graph.max_translation_residual,
                  "mosaicking task: the pose graph's translation bound (m)")
      ->capture_default_str();
  cmd->add_option("--mosaic-max-residual-deg", args->mosaic_pose_graph.max_rotation_residual_deg,
                  "mosaicking task: the pose graph's rotation bound (deg)")
      ->capture_default_str();
  cmd->add_option("--mosaic-min-consistent-pairs",
                  args->mosaic_pose_graph.min_consistent_pairs,
                  "mosaicking task: object pairs consistent with its pose a registration needs "
                  "to be an edge")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--mosaic-batch", args->mosaic_batch,
                  "mosaicking task: also the first this many sub-scenes of the evaluated scans as "
                  "ONE mosaic job (many rooms and their rescans: edges between rooms), e.g. 200; "
                  "0 = none")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--mosaic-corrupt-fraction", args->mosaic_corrupt_fraction,
                  "mosaicking task: share of successful edges replaced by wrong transforms")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--localization-scenarios", args->localization_scenarios,
                  "localization task: the paper's Table 7 rows, unchanged (i), changed_scan (ii), "
                  "changed_local (iii)")
      ->delimiter(',')
      ->check(CLI::IsMember({"unchanged", "changed_scan", "changed_local"}))
      ->capture_default_str();
  cmd->add_option("--localization-subscenes", args->localization_subscenes,
                  "localization task: (i) on the first this many sub-scenes of the split (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--localization-rescans", args->localization_rescans,
                  "localization task: (ii) and (iii) on the first this many rescans of the split "
                  "(0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--localization-refine", args->localization_refinement.enabled,
                  "localization task: refine the pose on the whole map (true/false)")
      ->capture_default_str();
  cmd->add_option("--localization-min-gain", args->localization_refinement.min_gain,
                  "localization task: map fitness the refined pose must gain over the "
                  "registration's")
      ->capture_default_str();
  cmd->add_option("--localization-run-below", args->localization_refinement.run_below_fitness,
                  "localization task: refine only registrations whose map fitness is below this "
                  "(1 = always)")
      ->capture_default_str();
  cmd->add_option("--localization-min-fitness", args->localization_refinement.min_fitness,
                  "localization task: map fitness the refined pose must reach")
      ->capture_default_str();
  cmd->add_option("--localization-inlier", args->localization_refinement.inlier_distance,
                  "localization task: distance (m) within which a scan point is on the map")
      ->capture_default_str();
  cmd->add_option("--localization-schedule", args->localization_refinement.schedule,
                  "localization task: the refinement's correspondence distances (m), e.g. "
                  "0.8,0.4,0.2,0.1,0.05")
      ->delimiter(',');
  cmd->add_option("--changes-rescans", args->changes_rescans,
                  "changes task: the first this many rescans of the split (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--changes-grid", args->changes_grid,
                "changes task: also the threshold grid on the same registrations (for tuning "
                "on validation)");
  cmd->add_option("--geometry-parts", args->geometry_parts,
                  "geometry task: overlap_check, registration, mosaicking")
      ->delimiter(',')
      ->check(CLI::IsMember({"overlap_check", "registration", "mosaicking"}))
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--precision",
         [args](const std::string& name) {
           args->precision =
               name == "bf16" ? model::kernels::Precision::kBf16 : model::kernels::Precision::kFp32;
         },
         "arithmetic of the models' object encoder: fp32 (the default) or bf16 (CPUs with "
         "AVX512-BF16; docs/model-speed.md)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
  cmd->callback([args, exit_code] {
    args->command_line = Invocation();
    const Status s = RunEval(*args);
    if (!s.ok()) {
      std::cerr << "eval: " << s.ToString() << "\n";
      *exit_code = 1;
    }
  });
}

}  // namespace sgalign::cli
