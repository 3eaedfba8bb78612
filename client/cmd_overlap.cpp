// `sgalign overlap SOURCE REFERENCE`: do two scenes overlap (alignment score xi > threshold)?
#include "client/commands.h"
#include "client/lib/pair_command.h"

namespace sgalign::cli {

void AddOverlapCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("overlap", "check whether two scenes overlap");
  auto args = std::make_shared<client::PairCommandArgs>();
  client::AddPairCommandFlags(cmd, args.get());
  cmd->callback([args, exit_code] {
    *exit_code = client::RunPairCommand("overlap", *args, [&](v1::SceneInput s, v1::SceneInput r) {
      return client::OverlapSpec(std::move(s), std::move(r), client::AlignOptionsOf(*args));
    });
  });
}

}  // namespace sgalign::cli
