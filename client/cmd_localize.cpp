// `sgalign localize SCAN MAP`: the pose of a local scan in a prior map, and which map object each
// of its objects is. MAP is a scene (a file the tool reads, a 3DSSG objects.json with --map-scan,
// or a scene ref) or "job:<id>" of a mosaic job that succeeded (its placed scenes fused into one
// map, docs/localization.md).
#include <iostream>
#include <string_view>

#include "client/commands.h"
#include "client/lib/alignment_client.h"
#include "client/lib/command_support.h"
#include "client/lib/job_report.h"

namespace sgalign::cli {
namespace {

constexpr std::string_view kJobPrefix = "job:";

struct LocalizeArgs {
  client::ConnectionFlags connection;
  std::string scan;
  std::string map;
  std::string scan_id;  // which scene of a file holding several
  std::string map_scan;
  bool no_wait = false;
  double wait_timeout_s = 3600;
  double job_timeout_s = 0;
  std::string idempotency_key;
  int top_k = 0;
  std::string modalities;
  std::string model_variant;
  bool no_map_refinement = false;
  double fuse_distance = 0;
};

// The one scene of `argument` (a ref, or a file; `pick` chooses among several by scene id).
StatusOr<client::NamedScene> ReadOneScene(const std::string& argument, const std::string& pick,
                                          const char* flag) {
  SGALIGN_ASSIGN_OR_RETURN(std::vector<client::NamedScene> read,
                           client::ReadScenes({argument}, false));
  if (read.size() == 1 && pick.empty()) return std::move(read.front());
  if (pick.empty()) {
    return InvalidArgument("{} holds {} scenes: choose one with {} ID", argument, read.size(),
                           flag);
  }
  for (client::NamedScene& s : read) {
    if (s.scene && s.scene->scene_id == pick) return std::move(s);
  }
  return NotFound("{} has no scene '{}' ({})", argument, pick, flag);
}

int RunLocalize(const LocalizeArgs& args) {
  const std::string name = "localize";
  auto scan = ReadOneScene(args.scan, args.scan_id, "--scan-id");
  if (!scan.ok()) return client::ReportError(name, scan.status());
  const bool mosaic_map = args.map.starts_with(kJobPrefix);
  std::vector<client::NamedScene> scenes = {std::move(*scan)};
  if (!mosaic_map) {
    auto map = ReadOneScene(args.map, args.map_scan, "--map-scan");
    if (!map.ok()) return client::ReportError(name, map.status());
    scenes.push_back(std::move(*map));
  } else if (args.map.size() == kJobPrefix.size()) {
    return client::ReportError(name, InvalidArgument("MAP job: needs a job id, e.g. job:<id>"));
  }
  auto connected = client::ConnectWith(args.connection);
  if (!connected.ok()) return client::ReportError(name, connected.status());
  client::AlignmentClient& client = **connected;
  if (Status s = client::UploadScenes(client, &scenes); !s.ok()) {
    return client::ReportError(name, s);
  }

  v1::LocalizeOptions options;
  v1::AlignOptions* align = options.mutable_registration()->mutable_align();
  align->set_modalities(args.modalities);
  align->set_model_variant(args.model_variant);
  if (args.top_k != 0) options.set_top_k(args.top_k);
  if (args.no_map_refinement) options.set_refine_on_map(false);
  if (args.fuse_distance > 0) options.set_fuse_distance(static_cast<float>(args.fuse_distance));
  const v1::SceneInput scan_input = client::SceneByRef(scenes[0].scene_ref);
  const v1::JobSpec spec =
      mosaic_map
          ? client::LocalizeInMosaic(scan_input, args.map.substr(kJobPrefix.size()), options)
          : client::LocalizeInScene(scan_input, client::SceneByRef(scenes[1].scene_ref), options);

  client::SubmitOptions submit;
  submit.idempotency_key = args.idempotency_key;
  if (args.job_timeout_s > 0) {
    submit.job_timeout =
        std::chrono::milliseconds(static_cast<std::int64_t>(args.job_timeout_s * 1000));
  }
  auto job = client.Submit(spec, submit);
  if (!job.ok()) return client::ReportError(name, job.status());
  if (args.no_wait) {
    std::cout << (args.connection.json ? client::ToJson(*job) + "\n" : job->job_id() + "\n");
    return 0;
  }
  auto done = client::WaitWithProgress(
      client, job->job_id(),
      std::chrono::milliseconds(static_cast<std::int64_t>(args.wait_timeout_s * 1000)));
  if (!done.ok()) return client::ReportError(name, done.status());
  return client::ReportJob(*done, args.connection.json);
}

}  // namespace

void AddLocalizeCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand(
      "localize", "the pose of a local scan in a prior map (a scene, or job:<id> of a mosaic)");
  auto args = std::make_shared<LocalizeArgs>();
  cmd->add_option("scan", args->scan, "the local scan: a file or a scene ref")->required();
  cmd->add_option("map", args->map,
                  "the map: a file or a scene ref, or job:<id> of a mosaic job that succeeded")
      ->required();
  cmd->add_option("--scan-id", args->scan_id, "the scan's scene id, where its file holds several");
  cmd->add_option("--map-scan", args->map_scan,
                  "the map's scene id, where its file holds several (e.g. a 3DSSG objects.json)");
  cmd->add_flag("--no-wait", args->no_wait, "print the job id and return at once");
  cmd->add_option("--wait-timeout", args->wait_timeout_s, "seconds to wait for the result")
      ->capture_default_str();
  cmd->add_option("--job-timeout", args->job_timeout_s,
                  "seconds after which the job fails (0 = no deadline)");
  cmd->add_option("--idempotency-key", args->idempotency_key,
                  "resubmitting with the same key returns the same job");
  cmd->add_option("--top-k", args->top_k, "candidates reported per scan object (1..50)");
  cmd->add_option("--modalities", args->modalities, "subset of P,S,R,A");
  cmd->add_option("--model-variant", args->model_variant, "model variant");
  cmd->add_flag("--no-map-refinement", args->no_map_refinement,
                "keep the registration's pose (no refinement on the whole map)");
  cmd->add_option("--fuse-distance", args->fuse_distance,
                  "mosaic maps: distance (m) within which a fifth of the points of two matched "
                  "objects must lie for them to be fused (service default 0.1)");
  client::AddConnectionFlags(cmd, &args->connection);
  cmd->callback([args, exit_code] { *exit_code = RunLocalize(*args); });
}

}  // namespace sgalign::cli
