// --model and --vocab of the offline commands (eval, tune, embed, features). Left out, they are
// the shipped files, found exactly as sgalign-server finds them (sgalign/model/shipped_models.h):
// the model is models/sgalign-inv.safetensors (the service's default variant) from ./models/,
// the source tree's models/ as seen from the binary, or <prefix>/share/sgalign/models/; the
// vocabulary is the one the model in use names (data/vocab/attributes-v1.txt for both shipped
// models), whether that model was given or found.
//
// The defaults are filled in once the subcommand's command line is parsed (after --help), before
// its callback runs; when a default cannot be found the command stops with a usage error that
// names the places searched and the flag to give.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace sgalign::cli {

// Declares --model on `cmd` (when `model` is not null) and --vocab (when `vocab` is not null).
// Without --model, `vocab` defaults to the vocabulary of the default shipped model.
// `vocab_needed`, when set, says whether this run reads the vocabulary at all (no default is
// looked for, and none is required, when it returns false).
void AddModelOptions(CLI::App* cmd, std::string* model, std::string* vocab,
                     std::function<bool()> vocab_needed = {});

}  // namespace sgalign::cli
