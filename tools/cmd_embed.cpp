// `sgalign embed`: the SGAligner model (sgalign/model) run on every scene of a feature export.
//
//   sgalign embed [--model M.safetensors] --features FEATDIR [--modalities P,S,R,A]
//                 [--threads N] [--pair-origin] --out OUTDIR
//
// Writes OUTDIR/joint.npy [rows, 100 k], OUTDIR/<K>.npy [rows, 100] per enabled modality K and
// OUTDIR/index.json (which rows belong to which scene; docs/model-format.md, "sgalign embed").
// Origin of the object encoder: by default each scene's own centre, one block of rows per scene
// in export order (the rows of the export itself). With --pair-origin, the paper's rule: per
// pair, the source and then the reference scene, both with the source scene's centre.
// Scenes are embedded in parallel on N threads (one model, one workspace per thread); the
// result does not depend on N. Nothing is written unless every scene was embedded.
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/io/file_io.h"
#include "sgalign/io/npy.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/model/shipped_models.h"
#include "sgalign/preprocess/feature_export.h"
#include "tools/commands.h"

namespace sgalign::cli {
namespace {

using model::Modalities;
using model::Modality;

struct EmbedCommandOptions {
  std::string model;
  std::string features;
  std::string modalities;  // empty: the modalities the model was trained with
  int threads = 1;
  bool pair_origin = false;
  std::string out;
};

// One Embed() call: a scene with its origin, and where its rows go.
struct EmbedJob {
  int scene = 0;
  int pair = -1;      // --pair-origin only
  bool source = true;  // --pair-origin: the pair's source (true) or reference scene
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Index row_offset = 0;
};

std::vector<EmbedJob> PlanJobs(const FeatureSet& set, bool pair_origin, Eigen::Index* rows) {
  std::vector<EmbedJob> jobs;
  *rows = 0;
  auto add = [&](int scene, int pair, bool source, const Eigen::Vector3f& origin) {
    jobs.push_back({scene, pair, source, origin, *rows});
    *rows += set.scenes[static_cast<std::size_t>(scene)].num_objects();
  };
  if (!pair_origin) {
    for (std::size_t s = 0; s < set.scenes.size(); ++s) {
      add(static_cast<int>(s), -1, true, set.scenes[s].centre);
    }
    return jobs;
  }
  for (std::size_t p = 0; p < set.pairs.size(); ++p) {
    const FeaturePair& pair = set.pairs[p];
    const Eigen::Vector3f origin = set.scenes[static_cast<std::size_t>(pair.src)].centre;
    add(pair.src, static_cast<int>(p), true, origin);
    add(pair.ref, static_cast<int>(p), false, origin);
  }
  return jobs;
}

struct EmbeddingTables {
  RowMatrixXf joint;
  std::array<RowMatrixXf, model::kNumModalities> per_modality;
  std::array<float, model::kNumModalities> weights{};
};

// Runs every job on `threads` threads; the first error (by job order) wins.
Status EmbedAll(const model::SgalignerModel& sgaligner, const FeatureSet& set,
                const std::vector<EmbedJob>& jobs, Modalities enabled, int threads,
                EmbeddingTables* tables) {
  std::vector<Status> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    model::EmbeddingWorkspace workspace;
    model::SceneEmbeddings out;
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      const EmbedJob& job = jobs[j];
      const SceneFeatures& scene = set.scenes[static_cast<std::size_t>(job.scene)];
      errors[j] = sgaligner.Embed(scene, job.origin, enabled, &workspace, &out);
      if (!errors[j].ok()) continue;
      const Eigen::Index n = scene.num_objects();
      tables->joint.middleRows(job.row_offset, n) = out.joint;
      for (const Modality m : model::kModalityOrder) {
        if (!enabled.Has(m)) continue;
        tables->per_modality[static_cast<int>(m)].middleRows(job.row_offset, n) = out.of(m);
      }
      if (j == 0) tables->weights = out.weights;
    }
  };
  std::vector<std::thread> pool;
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(jobs.size())));
  try {
    for (int t = 1; t < workers; ++t) pool.emplace_back(worker);
  } catch (const std::system_error&) {
    // Fewer threads: the ones started and this one share the jobs.
  }
  worker();
  for (std::thread& t : pool) t.join();
  for (const Status& s : errors) {
    if (!s.ok()) return s;
  }
  if (jobs.empty()) tables->weights = model::ModalityWeights(sgaligner.weights().modality_logits, enabled);
  return Status::Ok();
}

Status WriteTable(const std::filesystem::path& file, const RowMatrixXf& table) {
  return WriteNpyFloat32(file,
                         {static_cast<std::size_t>(table.rows()),
                          static_cast<std::size_t>(table.cols())},
                         std::span<const float>(table.data(), static_cast<std::size_t>(table.size())));
}

nlohmann::ordered_json IndexJson(const EmbedCommandOptions& options, const FeatureSet& set,
                                 const std::vector<EmbedJob>& jobs, Modalities enabled,
                                 const EmbeddingTables& tables, Eigen::Index rows) {
  using Json = nlohmann::ordered_json;
  Json weights = Json::object();
  for (const Modality m : model::kModalityOrder) {
    if (enabled.Has(m)) weights[std::string(1, model::ModalityLetter(m))] =
        tables.weights[static_cast<int>(m)];
  }
  Json blocks = Json::array();
  for (const EmbedJob& job : jobs) {
    const SceneFeatures& scene = set.scenes[static_cast<std::size_t>(job.scene)];
    Json block = {{"scene", scene.scene_id},
                  {"scene_index", job.scene},
                  {"row_offset", job.row_offset},
                  {"num_objects", scene.num_objects()}};
    if (options.pair_origin) {
      block["pair"] = job.pair;
      block["role"] = job.source ? "src" : "ref";
    }
    blocks.push_back(std::move(block));
  }
  return Json{{"format", "sgalign-embeddings"},
              {"version", 1},
              {"model", options.model},
              {"features", options.features},
              {"modalities", enabled.ToString()},
              {"modality_weights", std::move(weights)},
              {"origin", options.pair_origin ? "pair-source-centre" : "scene-centre"},
              {"rows", rows},
              {"joint_dims", model::SgalignerModel::JointDims(enabled)},
              {"blocks", std::move(blocks)}};
}

int Fail(const Status& status) {
  fmt::print(stderr, "embed: {}\n", status.ToString());
  return 1;
}

// Without --model: the shipped model that reads the export's frame (sgalign-inv for invariant
// features, sgaligner for world-frame ones), found as sgalign-server finds it.
StatusOr<std::string> ShippedModelFor(const FeatureSet& set) {
  const bool invariant =
      !set.scenes.empty() && set.scenes.front().frame == FeatureFrame::kInvariant;
  const std::string_view name =
      invariant ? model::kShippedInvariantModelFile : model::kShippedWorldModelFile;
  for (const std::filesystem::path& file : model::FindShippedModels()) {
    if (file.filename() == name) return file.string();
  }
  std::string searched;
  for (const std::filesystem::path& dir : model::ShippedModelDirs()) {
    searched += (searched.empty() ? "" : ", ") + (dir / name).string();
  }
  return NotFound("no --model and no shipped model for {} features: none of {} exists",
                  invariant ? "invariant" : "world-frame", searched);
}

int RunEmbed(EmbedCommandOptions options) {
  StatusOr<FeatureSet> set = ReadFeatureSet(options.features);
  if (!set.ok()) return Fail(set.status());
  if (options.model.empty()) {
    StatusOr<std::string> shipped = ShippedModelFor(*set);
    if (!shipped.ok()) return Fail(shipped.status());
    options.model = *shipped;
  }
  model::ModelOptions model_options;  // threads per Embed() call: 1; scenes run in parallel
  StatusOr<std::unique_ptr<model::SgalignerModel>> loaded =
      model::SgalignerModel::Load(options.model, model_options);
  if (!loaded.ok()) return Fail(loaded.status());
  const model::SgalignerModel& sgaligner = **loaded;

  Modalities enabled = sgaligner.info().trained;
  if (!options.modalities.empty()) {
    StatusOr<Modalities> parsed = Modalities::Parse(options.modalities);
    if (!parsed.ok()) {
      fmt::print(stderr, "embed: --modalities: {}\n", parsed.status().message());
      return 2;
    }
    enabled = *parsed;
  }

  if (enabled.Has(Modality::kAttribute) && set->vocab_size != sgaligner.info().vocab_size) {
    return Fail(InvalidArgument(
        "{}: the features have {} attribute words, the model {} (vocabulary \"{}\" vs \"{}\")",
        options.features, set->vocab_size, sgaligner.info().vocab_size, set->vocabulary,
        sgaligner.info().vocabulary));
  }
  if (options.pair_origin && set->pairs.empty()) {
    return Fail(InvalidArgument("{}: --pair-origin needs pairs, the export has none",
                                options.features));
  }

  Eigen::Index rows = 0;
  const std::vector<EmbedJob> jobs = PlanJobs(*set, options.pair_origin, &rows);
  EmbeddingTables tables;
  tables.joint.resize(rows, model::SgalignerModel::JointDims(enabled));
  for (const Modality m : model::kModalityOrder) {
    if (enabled.Has(m)) tables.per_modality[static_cast<int>(m)].resize(rows, model::kEmbeddingDims);
  }
  if (Status s = EmbedAll(sgaligner, *set, jobs, enabled, options.threads, &tables); !s.ok()) {
    return Fail(s);
  }

  const std::filesystem::path out = options.out;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Fail(IoError("{}: cannot create the directory: {}", out.string(), ec.message()));
  if (Status s = WriteTable(out / "joint.npy", tables.joint); !s.ok()) return Fail(s);
  for (const Modality m : model::kModalityOrder) {
    if (!enabled.Has(m)) continue;
    const std::string name = std::string(1, model::ModalityLetter(m)) + ".npy";
    if (Status s = WriteTable(out / name, tables.per_modality[static_cast<int>(m)]); !s.ok()) {
      return Fail(s);
    }
  }
  const std::string index =
      IndexJson(options, *set, jobs, enabled, tables, rows).dump(1) + "\n";
  if (Status s = WriteFileAtomically(out / "index.json", index); !s.ok()) return Fail(s);

  fmt::print("embedded {} scene{} ({} rows, modalities {}, {} kernels, origin: {}) -> {}\n",
             jobs.size(), jobs.size() == 1 ? "" : "s", rows, enabled.ToString(),
             model::kernels::InstructionSetName(sgaligner.instruction_set()),
             options.pair_origin ? "source centre per pair" : "own centre per scene",
             out.string());
  return 0;
}

}  // namespace

void AddEmbedCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<EmbedCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "embed", "Run the SGAligner model on a feature export: joint and per-modality embeddings");
  cmd->add_option("--model", options->model,
                  "model weights (safetensors, docs/model-format.md); default: the shipped model "
                  "of the features' frame (models/sgalign-inv.safetensors for --frame invariant, "
                  "models/sgaligner.safetensors for world), found as sgalign-server finds it");
  cmd->add_option("--features", options->features, "feature export directory (sgalign features)")
      ->required();
  cmd->add_option("--modalities", options->modalities,
                  "enabled modalities, e.g. P,S,R,A or P+S (default: those the model was "
                  "trained with)");
  cmd->add_option("--threads", options->threads, "scenes embedded in parallel")
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--pair-origin", options->pair_origin,
                "embed every pair with its source scene's centre as origin (the paper's rule) "
                "instead of each scene with its own centre");
  cmd->add_option("--out", options->out, "output directory")->required();
  cmd->callback([options, exit_code] { *exit_code = RunEmbed(*options); });
}

}  // namespace sgalign::cli
