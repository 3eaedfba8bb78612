// `sgalign`: the command-line tool (`sgalign --help`; docs/service.md for the client). One program
// with two kinds of subcommand: the offline tools (tools/commands.h) and the service client
// (client/commands.h); this file is the one place that knows both.
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "client/commands.h"
#include "tools/commands.h"

int main(int argc, char** argv) {
  std::string invocation;
  for (int i = 0; i < argc; ++i) {
    std::string arg = i == 0 ? std::string("sgalign") : std::string(argv[i]);
    if (!invocation.empty()) invocation += ' ';
    invocation += arg;
  }
  sgalign::cli::SetInvocation(std::move(invocation));
  CLI::App app{"sgalign: 3D scene graph alignment (SGAligner) tools and client"};
  app.require_subcommand(1);
  int exit_code = 0;
  sgalign::cli::AddInspectCommand(app, &exit_code);
  sgalign::cli::AddGenerateCommand(app, &exit_code);
  sgalign::cli::AddStatsCommand(app, &exit_code);
  sgalign::cli::AddFeaturesCommand(app, &exit_code);
  sgalign::cli::AddEmbedCommand(app, &exit_code);
  sgalign::cli::AddEvalCommand(app, &exit_code);
  sgalign::cli::AddTuneCommand(app, &exit_code);
  sgalign::cli::AddUploadCommand(app, &exit_code);
  sgalign::cli::AddAlignCommand(app, &exit_code);
  sgalign::cli::AddOverlapCommand(app, &exit_code);
  sgalign::cli::AddRegisterCommand(app, &exit_code);
  sgalign::cli::AddMosaicCommand(app, &exit_code);
  sgalign::cli::AddChangesCommand(app, &exit_code);
  sgalign::cli::AddLocalizeCommand(app, &exit_code);
  sgalign::cli::AddJobsCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}
