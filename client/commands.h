// The service client's subcommands of the `sgalign` command-line tool (--server, --token;
// docs/service.md): they talk to a server through the client library (client/lib) and the API
// (proto/), nothing else. The offline subcommands are in tools/commands.h. Each Add*Command()
// registers one subcommand on the app; when it runs, its callback stores the process exit code
// in *exit_code (0 success, 1 failure with the reason printed on stderr, 2 bad usage).
#pragma once

#include <CLI/CLI.hpp>

namespace sgalign::cli {

void AddUploadCommand(CLI::App& app, int* exit_code);    // upload FILE...
void AddAlignCommand(CLI::App& app, int* exit_code);     // align SOURCE REFERENCE
void AddOverlapCommand(CLI::App& app, int* exit_code);   // overlap SOURCE REFERENCE
void AddRegisterCommand(CLI::App& app, int* exit_code);  // register SOURCE REFERENCE
void AddMosaicCommand(CLI::App& app, int* exit_code);    // mosaic SCENE... [--ply OUT]
void AddChangesCommand(CLI::App& app, int* exit_code);   // changes REFERENCE RESCAN
void AddLocalizeCommand(CLI::App& app, int* exit_code);  // localize SCAN MAP|job:<id>
void AddJobsCommand(CLI::App& app, int* exit_code);      // jobs get|wait|cancel|list

}  // namespace sgalign::cli
