// `sgalign mosaic SCENE...`: places every scene of a batch in the frame of one origin scene,
// optionally writing the merged map as a PLY with one colour per scene. --mosaic global (the
// default): every pair screened, the candidates registered and combined by the robust pose graph
// (docs/mosaicking.md); --mosaic to_origin: each scene registered to the origin, as in the paper.
#include <iostream>
#include <optional>

#include "client/commands.h"
#include "client/lib/command_support.h"
#include "client/lib/job_report.h"
#include "proto/scene_graph_proto.h"
#include "sgalign/io/ply.h"

namespace sgalign::cli {
namespace {

// The scene's object points (or its scan cloud when it has one) moved by `pose` (row-major).
PointCloud PlacedCloud(const SceneGraph& scene, const v1::Transform& pose) {
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = pose.m(4 * r + c);
  }
  PointCloud out;
  auto add = [&](const PointCloud& cloud) {
    for (std::size_t i = 0; i < cloud.xyz.size(); ++i) {
      out.xyz.push_back(m.topLeftCorner<3, 3>() * cloud.xyz[i] + m.topRightCorner<3, 1>());
    }
  };
  if (scene.scan_cloud && !scene.scan_cloud->points.empty()) {
    add(scene.scan_cloud->points);
  } else {
    for (const SceneObject& o : scene.objects) add(o.points);
  }
  return out;
}

}  // namespace

void AddMosaicCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("mosaic", "place a batch of scenes in one common frame");
  struct Args {
    client::ConnectionFlags connection;
    std::vector<std::string> scenes;
    int origin = 0;
    std::string ply;
    bool ascii = false;
    bool no_wait = false;
    double wait_timeout_s = 3600;
    std::string idempotency_key;
    std::string method = "node";
    std::string mosaic = "global";
    std::optional<int> top_k;
    std::optional<float> min_score;
    std::string pose_graph = "4dof";
    std::optional<float> max_residual_m;
    std::optional<float> max_residual_deg;
    std::optional<int> min_consistent_pairs;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("scenes", args->scenes, "scene files (every scene in each) or scene refs")
      ->required();
  cmd->add_option("--origin", args->origin, "index of the scene whose frame is the map frame")
      ->capture_default_str();
  cmd->add_option("--ply", args->ply, "write the merged map here (one colour per scene)");
  cmd->add_flag("--ascii", args->ascii, "ASCII PLY instead of binary");
  cmd->add_flag("--no-wait", args->no_wait, "print the job id and return at once");
  cmd->add_option("--wait-timeout", args->wait_timeout_s, "seconds to wait")->capture_default_str();
  cmd->add_option("--idempotency-key", args->idempotency_key, "resubmit-safe key");
  cmd->add_option("--method", args->method, "registration: node or full")
      ->check(CLI::IsMember({"node", "full"}));
  cmd->add_option("--mosaic", args->mosaic,
                  "global: screen all pairs, robust pose graph; to_origin: the paper's protocol")
      ->check(CLI::IsMember({"global", "to_origin"}))
      ->capture_default_str();
  cmd->add_option("--top-k", args->top_k, "global: partners kept per scene by the screening [4]");
  cmd->add_option("--min-score", args->min_score,
                  "global: also every pair with this screening score or more [0.8]");
  cmd->add_option("--pose-graph", args->pose_graph,
                  "global: 4dof (yaw about gravity + translation) or 6dof")
      ->check(CLI::IsMember({"4dof", "6dof"}))
      ->capture_default_str();
  cmd->add_option("--max-residual-m", args->max_residual_m,
                  "global: an edge farther than this from the poses is rejected [0.25]");
  cmd->add_option("--max-residual-deg", args->max_residual_deg,
                  "global: ... or rotated farther than this [5]");
  cmd->add_option("--min-consistent-pairs", args->min_consistent_pairs,
                  "global: a registration becomes an edge only with this many object pairs "
                  "consistent with its pose [7]")
      ->check(CLI::Range(0, 1000));
  client::AddConnectionFlags(cmd, &args->connection);
  cmd->callback([args, exit_code] {
    auto scenes = client::ReadScenes(args->scenes, false);
    if (!scenes.ok()) {
      *exit_code = client::ReportError("mosaic", scenes.status());
      return;
    }
    auto connected = client::ConnectWith(args->connection);
    if (!connected.ok()) {
      *exit_code = client::ReportError("mosaic", connected.status());
      return;
    }
    client::AlignmentClient& c = **connected;
    if (Status s = client::UploadScenes(c, &*scenes); !s.ok()) {
      *exit_code = client::ReportError("mosaic", s);
      return;
    }
    std::vector<v1::SceneInput> inputs;
    for (const client::NamedScene& s : *scenes) inputs.push_back(client::SceneByRef(s.scene_ref));
    v1::MosaicOptions options;
    options.set_origin_index(args->origin);
    options.mutable_registration()->set_method(args->method == "full"
                                                   ? v1::REGISTRATION_METHOD_FULL_CLOUD
                                                   : v1::REGISTRATION_METHOD_NODE_MATCHES);
    options.set_method(args->mosaic == "to_origin" ? v1::MOSAIC_METHOD_TO_ORIGIN
                                                   : v1::MOSAIC_METHOD_GLOBAL);
    if (args->top_k) options.mutable_screening()->set_top_k(*args->top_k);
    if (args->min_score) options.mutable_screening()->set_min_score(*args->min_score);
    options.mutable_pose_graph()->set_model(args->pose_graph == "6dof"
                                                ? v1::POSE_GRAPH_MODEL_RIGID
                                                : v1::POSE_GRAPH_MODEL_YAW_TRANSLATION);
    if (args->max_residual_m)
      options.mutable_pose_graph()->set_max_translation_residual(*args->max_residual_m);
    if (args->max_residual_deg)
      options.mutable_pose_graph()->set_max_rotation_residual_deg(*args->max_residual_deg);
    if (args->min_consistent_pairs)
      options.mutable_pose_graph()->set_min_consistent_pairs(*args->min_consistent_pairs);
    client::SubmitOptions submit;
    submit.idempotency_key = args->idempotency_key;
    auto job = c.Submit(client::MosaicSpec(std::move(inputs), options), submit);
    if (!job.ok()) {
      *exit_code = client::ReportError("mosaic", job.status());
      return;
    }
    if (args->no_wait) {
      std::cout << job->job_id() << "\n";
      *exit_code = 0;
      return;
    }
    auto done = client::WaitWithProgress(
        c, job->job_id(),
        std::chrono::milliseconds(static_cast<std::int64_t>(args->wait_timeout_s * 1000)));
    if (!done.ok()) {
      *exit_code = client::ReportError("mosaic", done.status());
      return;
    }
    *exit_code = client::ReportJob(*done, args->connection.json);
    if (*exit_code != 0 || args->ply.empty()) return;

    // The merged map: every placed scene moved into the origin frame.
    std::vector<PointCloud> placed;
    for (const v1::ScenePose& pose : done->result().mosaic().poses()) {
      if (!pose.placed()) continue;
      const client::NamedScene& named = (*scenes)[static_cast<std::size_t>(pose.scene_index())];
      SceneGraph scene;
      if (named.scene) {
        scene = *named.scene;
      } else {
        auto fetched = c.GetScene(named.scene_ref, true);
        if (!fetched.ok()) {
          *exit_code = client::ReportError("mosaic", fetched.status());
          return;
        }
        auto decoded = SceneFromProto(fetched->scene());
        if (!decoded.ok()) {
          *exit_code = client::ReportError("mosaic", decoded.status());
          return;
        }
        scene = std::move(*decoded);
      }
      placed.push_back(PlacedCloud(scene, pose.pose()));
    }
    std::vector<const PointCloud*> parts;
    for (const PointCloud& p : placed) parts.push_back(&p);
    Status written = WriteColouredPartsPly(
        args->ply, parts, args->ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    if (!written.ok()) {
      *exit_code = client::ReportError("mosaic", written);
      return;
    }
    std::cerr << "wrote " << args->ply << " (" << parts.size() << " scenes)\n";
  });
}

}  // namespace sgalign::cli
