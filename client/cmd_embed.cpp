#include "client/commands.h"

namespace sgalign::cli {

void AddEmbedCommand(CLI::App& app, int* exit_code) {
  (void)app;
  (void)exit_code;
}

}  // namespace sgalign::cli
