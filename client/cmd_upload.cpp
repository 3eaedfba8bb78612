// `sgalign upload FILE...`: stores scene graphs in the service once (content-addressed) and
// prints their scene refs, for later jobs that refer to them.
#include <iostream>

#include <fmt/format.h>

#include "client/commands.h"
#include "client/lib/command_support.h"
#include "client/lib/job_report.h"

namespace sgalign::cli {

void AddUploadCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("upload", "upload scene graphs to the service; prints scene refs");
  struct Args {
    client::ConnectionFlags connection;
    std::vector<std::string> files;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("files", args->files, "scene files (any format LoadAnyInput reads)")
      ->required();
  client::AddConnectionFlags(cmd, &args->connection);
  cmd->callback([args, exit_code] {
    auto scenes = client::ReadScenes(args->files, false);
    if (!scenes.ok()) {
      *exit_code = client::ReportError("upload", scenes.status());
      return;
    }
    auto connected = client::ConnectWith(args->connection);
    if (!connected.ok()) {
      *exit_code = client::ReportError("upload", connected.status());
      return;
    }
    client::AlignmentClient& c = **connected;
    if (!args->connection.json) {
      std::cout << fmt::format("{:<71}  {:>7}  {:>9}  {:<8}  {}\n", "scene ref", "objects",
                               "points", "stored", "scene");
    }
    for (const client::NamedScene& s : *scenes) {
      if (!s.scene) continue;  // a ref is already stored
      auto uploaded = c.UploadScene(*s.scene);
      if (!uploaded.ok()) {
        *exit_code = client::ReportError("upload", uploaded.status().WithContext(s.argument));
        return;
      }
      if (args->connection.json) {
        std::cout << client::ToJson(*uploaded) << "\n";
      } else {
        std::cout << fmt::format("{:<71}  {:>7}  {:>9}  {:<8}  {} ({})\n", uploaded->scene_ref(),
                                 uploaded->num_objects(), uploaded->num_points(),
                                 uploaded->created() ? "new" : "existing", s.scene->scene_id,
                                 s.argument);
      }
    }
    *exit_code = 0;
  });
}

}  // namespace sgalign::cli
