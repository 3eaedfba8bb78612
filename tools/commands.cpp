#include "tools/commands.h"

#include <utility>

namespace sgalign::cli {
namespace {
std::string g_invocation;  // written once by main() before any command runs
}  // namespace

const std::string& Invocation() { return g_invocation; }

void SetInvocation(std::string command_line) { g_invocation = std::move(command_line); }

}  // namespace sgalign::cli
