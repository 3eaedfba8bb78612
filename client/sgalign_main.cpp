// `sgalign`: the command-line tool. See `sgalign --help` and docs/cli.md.
#include <CLI/CLI.hpp>

#include "client/commands.h"

namespace sgalign::cli {
namespace {
std::string g_invocation;  // written once in main() before any command runs
}  // namespace

const std::string& Invocation() { return g_invocation; }

}  // namespace sgalign::cli

int main(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    std::string arg = i == 0 ? std::string("sgalign") : std::string(argv[i]);
    if (!sgalign::cli::g_invocation.empty()) sgalign::cli::g_invocation += ' ';
    sgalign::cli::g_invocation += arg;
  }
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
  sgalign::cli::AddJobsCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}
