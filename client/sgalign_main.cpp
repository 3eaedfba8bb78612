// `sgalign`: the command-line tool. See `sgalign --help` and docs/cli.md.
#include <CLI/CLI.hpp>

#include "client/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"sgalign: 3D scene graph alignment (SGAligner) tools and client"};
  app.require_subcommand(1);
  int exit_code = 0;
  sgalign::cli::AddInspectCommand(app, &exit_code);
  sgalign::cli::AddGenerateCommand(app, &exit_code);
  sgalign::cli::AddStatsCommand(app, &exit_code);
  sgalign::cli::AddFeaturesCommand(app, &exit_code);
  sgalign::cli::AddEmbedCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}
