#include "client/lib/pair_command.h"

#include <iostream>

#include "client/lib/job_report.h"

namespace sgalign::client {

void AddPairCommandFlags(CLI::App* command, PairCommandArgs* args) {
  command->add_option("source", args->source, "source scene: a file or a scene ref")->required();
  command->add_option("reference", args->reference, "reference scene: a file or a scene ref")
      ->required();
  command->add_flag("--no-wait", args->no_wait, "print the job id and return at once");
  command->add_option("--wait-timeout", args->wait_timeout_s, "seconds to wait for the result")
      ->capture_default_str();
  command->add_option("--job-timeout", args->job_timeout_s,
                      "seconds after which the job fails (0 = no deadline)");
  command->add_option("--idempotency-key", args->idempotency_key,
                      "resubmitting with the same key returns the same job");
  command->add_option("--top-k", args->top_k, "candidates per source object");
  command->add_option("--threshold", args->overlap_threshold, "overlap threshold on xi");
  command->add_option("--modalities", args->modalities, "subset of P,S,R,A");
  command->add_option("--model-variant", args->model_variant, "model variant");
  AddConnectionFlags(command, &args->connection);
}

v1::AlignOptions AlignOptionsOf(const PairCommandArgs& args) {
  v1::AlignOptions options;
  if (args.top_k != 0) options.set_top_k(args.top_k);
  if (args.overlap_threshold >= 0) {
    options.set_overlap_threshold(static_cast<float>(args.overlap_threshold));
  }
  options.set_modalities(args.modalities);
  options.set_model_variant(args.model_variant);
  return options;
}

int RunPairCommand(const std::string& name, const PairCommandArgs& args,
                   const std::function<v1::JobSpec(v1::SceneInput, v1::SceneInput)>& make_spec) {
  auto scenes = ReadScenes({args.source, args.reference}, true);
  if (!scenes.ok()) return ReportError(name, scenes.status());
  auto connected = ConnectWith(args.connection);
  if (!connected.ok()) return ReportError(name, connected.status());
  AlignmentClient& client = **connected;
  if (Status s = UploadScenes(client, &*scenes); !s.ok()) return ReportError(name, s);

  SubmitOptions submit;
  submit.idempotency_key = args.idempotency_key;
  if (args.job_timeout_s > 0) {
    submit.job_timeout =
        std::chrono::milliseconds(static_cast<std::int64_t>(args.job_timeout_s * 1000));
  }
  auto job = client.Submit(make_spec(SceneByRef((*scenes)[0].scene_ref),
                                     SceneByRef((*scenes)[1].scene_ref)),
                           submit);
  if (!job.ok()) return ReportError(name, job.status());
  if (args.no_wait) {
    std::cout << (args.connection.json ? ToJson(*job) + "\n" : job->job_id() + "\n");
    return 0;
  }
  auto done = WaitWithProgress(
      client, job->job_id(),
      std::chrono::milliseconds(static_cast<std::int64_t>(args.wait_timeout_s * 1000)));
  if (!done.ok()) return ReportError(name, done.status());
  return ReportJob(*done, args.connection.json);
}

}  // namespace sgalign::client
