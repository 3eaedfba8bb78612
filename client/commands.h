// Subcommands of the `sgalign` command-line tool. Each Add*Command() registers one subcommand
// on the app; when it runs, its callback stores the process exit code in *exit_code
// (0 success, 1 failure with the reason printed on stderr, 2 bad usage).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace sgalign::cli {

// The command line the tool was started with, for reports that must say how they were made.
const std::string& Invocation();

void AddInspectCommand(CLI::App& app, int* exit_code);   // inspect FILE...
void AddGenerateCommand(CLI::App& app, int* exit_code);  // generate --preset --seed --out
void AddStatsCommand(CLI::App& app, int* exit_code);     // stats DIR [--json]
void AddFeaturesCommand(CLI::App& app, int* exit_code);  // features: export model inputs
void AddEmbedCommand(CLI::App& app, int* exit_code);     // embed: run the model on features
void AddEvalCommand(CLI::App& app, int* exit_code);      // eval: the benchmark report
void AddTuneCommand(CLI::App& app, int* exit_code);      // tune: thresholds chosen on val
// Service clients (--server, --token; docs/service.md):
void AddUploadCommand(CLI::App& app, int* exit_code);    // upload FILE...
void AddAlignCommand(CLI::App& app, int* exit_code);     // align SOURCE REFERENCE
void AddOverlapCommand(CLI::App& app, int* exit_code);   // overlap SOURCE REFERENCE
void AddRegisterCommand(CLI::App& app, int* exit_code);  // register SOURCE REFERENCE
void AddMosaicCommand(CLI::App& app, int* exit_code);    // mosaic SCENE... [--ply OUT]
void AddJobsCommand(CLI::App& app, int* exit_code);      // jobs get|wait|cancel|list

}  // namespace sgalign::cli
