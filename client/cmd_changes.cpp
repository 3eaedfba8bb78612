// `sgalign changes REFERENCE RESCAN`: what changed in a room since its reference scan. The
// rescan (in its own frame) is registered to the reference and every object is unchanged,
// moved (with its motion), removed, added or relabelled; the report lists the changed ones.
#include "client/commands.h"
#include "client/lib/pair_command.h"

namespace sgalign::cli {

void AddChangesCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand(
      "changes", "what changed in a room: a rescan against its reference scan, object by object");
  struct Args {
    // pair.source is the reference scan, pair.reference the rescan (RunPairCommand's order).
    client::PairCommandArgs pair;
    double in_place_min_agreement = -1;
    double moved_min_agreement = -1;
    double min_motion_translation = -1;
    double max_motion = -1;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("reference", args->pair.source,
                  "the room's reference scan: a file or a scene ref")
      ->required();
  cmd->add_option("rescan", args->pair.reference, "the new scan of it: a file or a scene ref")
      ->required();
  cmd->add_flag("--no-wait", args->pair.no_wait, "print the job id and return at once");
  cmd->add_option("--wait-timeout", args->pair.wait_timeout_s, "seconds to wait for the result")
      ->capture_default_str();
  cmd->add_option("--job-timeout", args->pair.job_timeout_s,
                  "seconds after which the job fails (0 = no deadline)");
  cmd->add_option("--idempotency-key", args->pair.idempotency_key,
                  "resubmitting with the same key returns the same job");
  cmd->add_option("--model-variant", args->pair.model_variant, "model variant");
  cmd->add_option("--in-place-min-agreement", args->in_place_min_agreement,
                  "agreement of an object in place (service default 0.5)");
  cmd->add_option("--moved-min-agreement", args->moved_min_agreement,
                  "agreement of a moved object's fit (service default 0.6)");
  cmd->add_option("--min-motion", args->min_motion_translation,
                  "metres an object in place must shift to count as moved (service default 0.05)");
  cmd->add_option("--max-motion", args->max_motion,
                  "metres a moved object is searched for (service default 3)");
  client::AddConnectionFlags(cmd, &args->pair.connection);
  cmd->callback([args, exit_code] {
    v1::ChangeDetectionOptions options;
    options.mutable_registration()->mutable_align()->set_model_variant(args->pair.model_variant);
    if (args->in_place_min_agreement >= 0) {
      options.set_in_place_min_agreement(static_cast<float>(args->in_place_min_agreement));
    }
    if (args->moved_min_agreement >= 0) {
      options.set_moved_min_agreement(static_cast<float>(args->moved_min_agreement));
    }
    if (args->min_motion_translation >= 0) {
      options.set_min_motion_translation(static_cast<float>(args->min_motion_translation));
    }
    if (args->max_motion >= 0) options.set_max_motion(static_cast<float>(args->max_motion));
    *exit_code = client::RunPairCommand(
        "changes", args->pair, [&](v1::SceneInput reference, v1::SceneInput rescan) {
          return client::ChangesSpec(std::move(reference), std::move(rescan), options);
        });
  });
}

}  // namespace sgalign::cli
