// Bearer-token authentication of API calls, and the tenant of each token. Off by default; on
// when the server is given tokens: a file with one token per line (blank lines and lines
// starting with '#' ignored) and/or the environment variable SGALIGN_API_TOKENS (entries
// separated by commas). Each line or entry is "<token> <tenant>", or "<token>" alone, whose
// tenant is "default" (the format before tenants existed). Tenant names are 1 to 64 characters
// of [A-Za-z0-9._-] (service/store/tenant.h). Clients send "authorization: Bearer <token>"
// (gRPC metadata or the HTTP header); what they create belongs to the token's tenant.
//
// Only SHA-256 digests of the tokens are kept in memory, and a presented token is compared by
// digest, so the comparison time does not depend on how much of a token matched.
//
// Thread-safety: immutable after creation; Check() may be called from any thread.
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::service {

class TokenAuthenticator {
 public:
  TokenAuthenticator() = default;  // disabled: every call passes

  // Reads the tokens from `token_file` (empty path = none) and from the value of `env_tokens`
  // (comma-separated; empty = none). A named file that cannot be read is an error; so is a
  // token shorter than 16 characters (too easy to guess), an invalid tenant name, more than two
  // words on a line, and one token given for two different tenants.
  static StatusOr<TokenAuthenticator> Create(const std::string& token_file,
                                             std::string_view env_tokens);

  bool enabled() const { return !tenants_.empty(); }
  std::size_t token_count() const { return tenants_.size(); }

  // The tenant of the call, or UNAUTHENTICATED with the reason. `authorization` is the header's
  // value, exactly "Bearer <token>" (one space, nothing around the token); empty when the call
  // had none. Callers refuse a request that carries the header more than once before asking.
  // Disabled: every call is the tenant "default".
  StatusOr<std::string> Check(std::string_view authorization) const;

 private:
  std::map<std::string, std::string> tenants_;  // SHA-256 hex of a token -> its tenant
};

}  // namespace sgalign::service
