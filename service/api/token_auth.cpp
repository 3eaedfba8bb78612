#include "service/api/token_auth.h"

#include <fstream>
#include <sstream>

#include "service/api/scene_codec.h"
#include "service/store/tenant.h"

namespace sgalign::service {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// One line of the file or entry of the variable: "<token>" or "<token> <tenant>".
Status AddEntry(std::string_view entry, const std::string& origin,
                std::map<std::string, std::string>* out) {
  const auto space = entry.find_first_of(" \t");
  const std::string_view token = entry.substr(0, space);
  std::string_view tenant = kDefaultTenant;
  if (space != std::string_view::npos) {
    tenant = Trim(entry.substr(space));
    if (tenant.find_first_of(" \t") != std::string_view::npos) {
      return InvalidArgument("{}: expected '<token> <tenant>', found more words", origin);
    }
    if (!IsValidTenantName(tenant)) {
      return InvalidArgument("{}: tenant '{}' is not 1 to 64 characters of [A-Za-z0-9._-]", origin,
                             tenant);
    }
  }
  if (token.size() < 16) {
    return InvalidArgument("{}: a token of {} characters is too short (at least 16)", origin,
                           token.size());
  }
  const auto [it, added] = out->emplace(Sha256Hex(token), std::string(tenant));
  if (!added && it->second != tenant) {
    return InvalidArgument("{}: the token is given for tenants '{}' and '{}'", origin, it->second,
                           tenant);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<TokenAuthenticator> TokenAuthenticator::Create(const std::string& token_file,
                                                        std::string_view env_tokens) {
  TokenAuthenticator auth;
  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in) return IoError("cannot read the token file {}", token_file);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      const std::string_view entry = Trim(line);
      if (entry.empty() || entry.front() == '#') continue;
      SGALIGN_RETURN_IF_ERROR(
          AddEntry(entry, token_file + ":" + std::to_string(number), &auth.tenants_));
    }
  }
  std::string_view rest = env_tokens;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view entry = Trim(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    if (entry.empty()) continue;
    SGALIGN_RETURN_IF_ERROR(AddEntry(entry, "SGALIGN_API_TOKENS", &auth.tenants_));
  }
  return auth;
}

StatusOr<std::string> TokenAuthenticator::Check(std::string_view authorization) const {
  if (!enabled()) return std::string(kDefaultTenant);
  if (authorization.empty()) {
    return Status(StatusCode::kUnauthenticated,
                  "missing credentials: send 'authorization: Bearer <token>'");
  }
  constexpr std::string_view kScheme = "Bearer ";
  if (authorization.size() <= kScheme.size() ||
      authorization.substr(0, kScheme.size()) != kScheme) {
    return Status(StatusCode::kUnauthenticated, "the authorization value must be 'Bearer <token>'");
  }
  // Exactly one token after exactly one space: no padding, no second word.
  const std::string_view token = authorization.substr(kScheme.size());
  if (token.find_first_of(" \t\r\n") != std::string_view::npos) {
    return Status(StatusCode::kUnauthenticated, "the authorization value must be 'Bearer <token>'");
  }
  const auto it = tenants_.find(Sha256Hex(token));
  if (it == tenants_.end()) return Status(StatusCode::kUnauthenticated, "invalid token");
  return it->second;
}

}  // namespace sgalign::service
