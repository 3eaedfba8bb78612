#include "service/job_record.h"

#include <array>
#include <utility>

namespace sgalign::service {
namespace {

constexpr auto kKindNames = std::to_array<std::pair<JobKind, std::string_view>>({
    {JobKind::kAlign, "align"},
    {JobKind::kOverlap, "overlap"},
    {JobKind::kRegister, "register"},
    {JobKind::kMosaic, "mosaic"},
    {JobKind::kLocalize, "localize"},
    {JobKind::kChanges, "changes"},
});

constexpr std::array<std::pair<JobState, std::string_view>, 5> kStateNames = {{
    {JobState::kQueued, "queued"},
    {JobState::kRunning, "running"},
    {JobState::kSucceeded, "succeeded"},
    {JobState::kFailed, "failed"},
    {JobState::kCancelled, "cancelled"},
}};

}  // namespace

std::string_view JobKindName(JobKind kind) {
  for (const auto& [k, name] : kKindNames) {
    if (k == kind) return name;
  }
  return "unknown";
}

std::string_view JobStateName(JobState state) {
  for (const auto& [s, name] : kStateNames) {
    if (s == state) return name;
  }
  return "unknown";
}

std::optional<JobKind> JobKindFromName(std::string_view name) {
  for (const auto& [k, n] : kKindNames) {
    if (n == name) return k;
  }
  return std::nullopt;
}

std::optional<JobState> JobStateFromName(std::string_view name) {
  for (const auto& [s, n] : kStateNames) {
    if (n == name) return s;
  }
  return std::nullopt;
}

bool IsValidJobKind(int value) {
  for (const auto& [k, name] : kKindNames) {
    if (static_cast<int>(k) == value) return true;
  }
  return false;
}
bool IsValidJobState(int value) { return value >= 1 && value <= 5; }

}  // namespace sgalign::service
