// `sgalign align SOURCE REFERENCE`: node matching between two scene graphs on the service.
#include "client/commands.h"
#include "client/lib/pair_command.h"

namespace sgalign::cli {

void AddAlignCommand(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("align", "match the objects of two scenes (node matching)");
  auto args = std::make_shared<client::PairCommandArgs>();
  client::AddPairCommandFlags(cmd, args.get());
  cmd->callback([args, exit_code] {
    *exit_code = client::RunPairCommand("align", *args, [&](v1::SceneInput s, v1::SceneInput r) {
      return client::AlignSpec(std::move(s), std::move(r), client::AlignOptionsOf(*args));
    });
  });
}

}  // namespace sgalign::cli
