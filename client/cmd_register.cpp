// `sgalign register SOURCE REFERENCE`: the rigid transform mapping the source scene onto the
// reference scene, from node matches (SGAligner) or from the whole clouds (--method full).
#include "client/commands.h"
#include "client/lib/pair_command.h"

namespace sgalign::cli {

void AddRegisterCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("register", "register two scenes (4x4 rigid transform)");
  struct Args {
    client::PairCommandArgs pair;
    std::string method = "node";
    double inlier_threshold = 0;
    double confidence = 0;
    bool no_icp = false;
    bool full_cloud_fallback = false;
    bool no_full_cloud_fallback = false;
  };
  auto args = std::make_shared<Args>();
  client::AddPairCommandFlags(cmd, &args->pair);
  cmd->add_option("--method", args->method,
                  "node: correspondences between matched objects; full: whole-cloud baseline")
      ->check(CLI::IsMember({"node", "full"}))
      ->capture_default_str();
  cmd->add_option("--inlier-threshold", args->inlier_threshold, "metres (service default 0.03)");
  cmd->add_option("--confidence", args->confidence, "RANSAC confidence (service default 0.999)");
  cmd->add_flag("--no-icp", args->no_icp, "skip the ICP refinement");
  cmd->add_flag("--full-cloud-fallback", args->full_cloud_fallback,
                "register the whole clouds when the matched objects give no accepted fit (about a "
                "second a pair)");
  // The default since the fallback became opt-in; kept so that scripts using it still run.
  cmd->add_flag("--no-full-cloud-fallback", args->no_full_cloud_fallback)->group("");
  cmd->callback([args, exit_code] {
    v1::RegisterOptions options;
    *options.mutable_align() = client::AlignOptionsOf(args->pair);
    options.set_method(args->method == "full" ? v1::REGISTRATION_METHOD_FULL_CLOUD
                                              : v1::REGISTRATION_METHOD_NODE_MATCHES);
    if (args->inlier_threshold > 0) {
      options.set_inlier_threshold(static_cast<float>(args->inlier_threshold));
    }
    if (args->confidence > 0) options.set_confidence(args->confidence);
    if (args->no_icp) options.set_refine_icp(false);
    if (args->full_cloud_fallback && !args->no_full_cloud_fallback) {
      options.set_full_cloud_fallback(true);
    }
    *exit_code =
        client::RunPairCommand("register", args->pair, [&](v1::SceneInput s, v1::SceneInput r) {
          return client::RegisterSpec(std::move(s), std::move(r), options);
        });
  });
}

}  // namespace sgalign::cli
