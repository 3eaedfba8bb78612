// The shape shared by `sgalign align`, `overlap` and `register`: two scenes (files or refs),
// submit a job of one kind, wait with a progress bar (unless --no-wait), print the job.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "client/lib/command_support.h"

namespace sgalign::client {

struct PairCommandArgs {
  ConnectionFlags connection;
  std::string source;
  std::string reference;
  bool no_wait = false;
  double wait_timeout_s = 3600;
  double job_timeout_s = 0;      // 0 = none
  std::string idempotency_key;
  // AlignOptions, shared by all three kinds
  int top_k = 0;                 // 0 = service default
  double overlap_threshold = -1; // < 0 = service default
  std::string modalities;
  std::string model_variant;
};

// Adds the positional scenes and the common flags to `command`.
void AddPairCommandFlags(CLI::App* command, PairCommandArgs* args);
v1::AlignOptions AlignOptionsOf(const PairCommandArgs& args);

// Reads and uploads both scenes, builds the spec with `make_spec`, submits, waits, prints.
// Returns the exit code.
int RunPairCommand(const std::string& name, const PairCommandArgs& args,
                   const std::function<v1::JobSpec(v1::SceneInput, v1::SceneInput)>& make_spec);

}  // namespace sgalign::client
