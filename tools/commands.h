// The offline subcommands of the `sgalign` command-line tool: the benchmark, its statistics, the
// model's inputs and outputs, the evaluation report and the threshold tuning. They run the
// library (sgalign/*) in this process and never talk to a server; the service client's
// subcommands are in client/commands.h. Each Add*Command() registers one subcommand on the app;
// when it runs, its callback stores the process exit code in *exit_code (0 success, 1 failure
// with the reason printed on stderr, 2 bad usage).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace sgalign::cli {

// The command line the tool was started with, for reports that must say how they were made.
// Set once by main() before any command runs.
const std::string& Invocation();
void SetInvocation(std::string command_line);

void AddInspectCommand(CLI::App& app, int* exit_code);   // inspect FILE...
void AddGenerateCommand(CLI::App& app, int* exit_code);  // generate --preset --seed --out
void AddStatsCommand(CLI::App& app, int* exit_code);     // stats DIR [--json]
void AddFeaturesCommand(CLI::App& app, int* exit_code);  // features: export model inputs
void AddEmbedCommand(CLI::App& app, int* exit_code);     // embed: run the model on features
void AddEvalCommand(CLI::App& app, int* exit_code);      // eval: the benchmark report
void AddTuneCommand(CLI::App& app, int* exit_code);      // tune: thresholds chosen on val

}  // namespace sgalign::cli
