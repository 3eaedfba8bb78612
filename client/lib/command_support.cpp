#include "client/lib/command_support.h"

#include <unistd.h>

#include <iostream>

#include "client/lib/job_report.h"
#include "sgalign/io/load_any.h"

namespace sgalign::client {

void AddConnectionFlags(CLI::App* command, ConnectionFlags* flags) {
  command->add_option("--server", flags->server, "gRPC address of the service")
      ->envname("SGALIGN_SERVER")
      ->capture_default_str();
  command->add_option("--token", flags->token, "bearer token")->envname("SGALIGN_TOKEN");
  command->add_flag("--tls", flags->tls, "use TLS (system roots unless --tls-ca)");
  command->add_option("--tls-ca", flags->tls_ca, "PEM file of the roots to trust");
  command->add_option("--call-timeout", flags->timeout_s, "seconds per call")
      ->capture_default_str();
  command->add_flag("--json", flags->json, "print JSON instead of tables");
}

StatusOr<std::unique_ptr<AlignmentClient>> ConnectWith(const ConnectionFlags& flags) {
  ClientOptions options;
  options.server = flags.server;
  options.token = flags.token;
  options.tls = flags.tls;
  options.tls_ca_file = flags.tls_ca;
  if (!(flags.timeout_s > 0)) return InvalidArgument("--call-timeout must be positive");
  options.call_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(flags.timeout_s * 1000));
  return AlignmentClient::Connect(options);
}

StatusOr<std::vector<NamedScene>> ReadScenes(const std::vector<std::string>& arguments,
                                             bool one_per_argument) {
  std::vector<NamedScene> out;
  for (const std::string& arg : arguments) {
    if (arg.rfind("sha256:", 0) == 0) {
      out.push_back({arg, arg, std::nullopt});
      continue;
    }
    SGALIGN_ASSIGN_OR_RETURN(LoadedInput input, LoadAnyInput(arg));
    if (input.scenes.empty()) {
      return InvalidArgument("{}: holds a point cloud ({}), not a scene graph", arg, input.format);
    }
    if (one_per_argument && input.scenes.size() != 1) {
      return InvalidArgument("{}: holds {} scenes; this command takes one scene per argument "
                             "(upload them with `sgalign upload` and pass their scene refs)",
                             arg, input.scenes.size());
    }
    for (SceneGraph& scene : input.scenes) out.push_back({arg, "", std::move(scene)});
  }
  return out;
}

Status UploadScenes(AlignmentClient& client, std::vector<NamedScene>* scenes) {
  for (NamedScene& s : *scenes) {
    if (!s.scene) continue;
    auto uploaded = client.UploadScene(*s.scene);
    if (!uploaded.ok()) {
      return uploaded.status().WithContext(s.argument + " (scene " + s.scene->scene_id + ")");
    }
    s.scene_ref = uploaded->scene_ref();
  }
  return Status::Ok();
}

StatusOr<v1::Job> WaitWithProgress(AlignmentClient& client, const std::string& job_id,
                                   std::chrono::milliseconds timeout) {
  const bool terminal = isatty(STDERR_FILENO) == 1;
  bool drew = false;
  auto job = client.Follow(
      job_id,
      [&](const v1::Job& snapshot) {
        if (!terminal) return;
        std::cerr << "\r" << ProgressLine(snapshot) << "   " << std::flush;
        drew = true;
      },
      timeout);
  if (drew) std::cerr << "\n";
  return job;
}

int ReportJob(const v1::Job& job, bool json) {
  std::cout << (json ? ToJson(job) : FormatJob(job));
  if (json) std::cout << "\n";
  return job.state() == v1::JOB_STATE_SUCCEEDED ? 0 : 1;
}

int ReportError(const std::string& command, const Status& status) {
  std::cerr << "sgalign " << command << ": " << status.ToString() << "\n";
  return 1;
}

}  // namespace sgalign::client
