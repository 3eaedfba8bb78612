// Bearer-token authentication of API calls. Off by default; on when the server is given tokens:
// a file with one token per line (blank lines and lines starting with '#' ignored) and/or the
// environment variable SGALIGN_API_TOKENS (tokens separated by commas). Clients send
// "authorization: Bearer <token>" (gRPC metadata or the HTTP header).
//
// Only SHA-256 digests of the tokens are kept in memory, and a presented token is compared by
// digest, so the comparison time does not depend on how much of a token matched.
//
// Thread-safety: immutable after creation; Check() may be called from any thread.
#pragma once

#include <set>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::service {

class TokenAuthenticator {
 public:
  TokenAuthenticator() = default;  // disabled: every call passes

  // Reads the tokens from `token_file` (empty path = none) and from the value of `env_tokens`
  // (comma-separated; empty = none). A named file that cannot be read is an error; so is a
  // token shorter than 16 characters (too easy to guess).
  static StatusOr<TokenAuthenticator> Create(const std::string& token_file,
                                             std::string_view env_tokens);

  bool enabled() const { return !digests_.empty(); }
  std::size_t token_count() const { return digests_.size(); }

  // OK, or UNAUTHENTICATED with the reason. `authorization` is the header's value, exactly
  // "Bearer <token>" (one space, nothing around the token); empty when the call had none.
  // Callers refuse a request that carries the header more than once before asking.
  Status Check(std::string_view authorization) const;

 private:
  std::set<std::string> digests_;
};

}  // namespace sgalign::service
