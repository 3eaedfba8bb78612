#include "service/store/job_store.h"

#include "service/store/tenant.h"

namespace sgalign::service {

StatusOr<JobRecord> JobStore::GetOwned(const std::string& job_id, std::string_view tenant) {
  StatusOr<JobRecord> record = Get(job_id);
  const bool found = record.ok() && TenantOrDefault(record->tenant) == TenantOrDefault(tenant);
  if (found) return record;
  if (!record.ok() && record.status().code() != StatusCode::kNotFound) return record.status();
  return NotFound("job '{}' not found (never submitted by this tenant, or its result expired)",
                  job_id);
}

std::uint64_t JobStore::AddChangeListener(std::function<void(const std::string&)> listener) {
  std::lock_guard lock(listeners_mu_);
  const std::uint64_t id = next_listener_id_++;
  listeners_.emplace(id, std::move(listener));
  return id;
}

void JobStore::RemoveChangeListener(std::uint64_t listener_id) {
  std::lock_guard lock(listeners_mu_);
  listeners_.erase(listener_id);
}

void JobStore::NotifyChanged(const std::string& job_id) {
  std::lock_guard lock(listeners_mu_);
  for (const auto& [id, listener] : listeners_) listener(job_id);
}

}  // namespace sgalign::service
