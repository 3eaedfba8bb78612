#include "service/store/tenant.h"

#include <algorithm>

namespace sgalign::service {
namespace {

bool IsDefault(std::string_view tenant) { return TenantOrDefault(tenant) == kDefaultTenant; }

}  // namespace

bool IsValidTenantName(std::string_view tenant) {
  if (tenant.empty() || tenant.size() > 64) return false;
  return std::all_of(tenant.begin(), tenant.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

std::string IdempotencyIndexKey(std::string_view tenant, std::string_view key) {
  if (key.empty() || IsDefault(tenant)) return std::string(key);
  std::string out(tenant);
  out += ' ';
  out += key;
  return out;
}

std::string IdempotencyKeyOfIndexKey(std::string_view tenant, std::string_view index_key) {
  if (IsDefault(tenant)) return std::string(index_key);
  const std::size_t prefix = tenant.size() + 1;
  if (index_key.size() > prefix && index_key.substr(0, tenant.size()) == tenant &&
      index_key[tenant.size()] == ' ') {
    return std::string(index_key.substr(prefix));
  }
  return std::string(index_key);
}

std::string SceneStoreKey(std::string_view tenant, std::string_view scene_ref) {
  if (IsDefault(tenant)) return std::string(scene_ref);
  std::string out(tenant);
  out += '/';
  out += scene_ref;
  return out;
}

}  // namespace sgalign::service
