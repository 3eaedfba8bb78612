// Tenants: every token belongs to one (service/api/token_auth.h), and every job, scene and
// idempotency key belongs to the tenant whose token created it. A request of another tenant
// finds none of them: it gets NOT_FOUND, exactly as for an id that never existed.
//
// How the backends keep them apart:
// - jobs: JobRecord::tenant, checked on every read through the API (JobStore::GetOwned) and
//   filtered on in JobStore::List;
// - idempotency keys: the store indexes IdempotencyIndexKey(tenant, key), so two tenants may use
//   the same key for different jobs;
// - scenes: stored under SceneStoreKey(tenant, ref), so a tenant's scene is invisible to the
//   others (the same content uploaded by two tenants is stored once per tenant).
// The tenant "default" (the tenant of every token of an old-format token file, and of every
// request when authentication is off) maps to the unscoped keys, so records and scenes written
// before tenants existed stay where they were.
//
// Values only; no shared state.
#pragma once

#include <string>
#include <string_view>

namespace sgalign::service {

inline constexpr std::string_view kDefaultTenant = "default";

// 1 to 64 characters of [A-Za-z0-9._-]: no separator of the scoped keys can appear in a name.
bool IsValidTenantName(std::string_view tenant);

// The tenant of a stored record: "default" for records written before tenants existed.
inline std::string_view TenantOrDefault(std::string_view tenant) {
  return tenant.empty() ? kDefaultTenant : tenant;
}

// The key the job store indexes an idempotency key under: the key itself for the default
// tenant, "<tenant> <key>" otherwise (idempotency keys hold no spaces, request_validation.h).
std::string IdempotencyIndexKey(std::string_view tenant, std::string_view key);
// The inverse: the client's key from an index key of `tenant`.
std::string IdempotencyKeyOfIndexKey(std::string_view tenant, std::string_view index_key);

// The key a scene ref "sha256:<hex>" is stored under: the ref itself for the default tenant,
// "<tenant>/<ref>" otherwise.
std::string SceneStoreKey(std::string_view tenant, std::string_view scene_ref);

}  // namespace sgalign::service
