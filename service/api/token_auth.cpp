#include "service/api/token_auth.h"

#include <fstream>
#include <sstream>

#include "service/api/scene_codec.h"

namespace sgalign::service {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

Status AddToken(std::string_view token, const std::string& origin, std::set<std::string>* out) {
  if (token.size() < 16) {
    return InvalidArgument("{}: a token of {} characters is too short (at least 16)", origin,
                           token.size());
  }
  out->insert(Sha256Hex(token));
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
      const std::string_view token = Trim(line);
      if (token.empty() || token.front() == '#') continue;
      SGALIGN_RETURN_IF_ERROR(
          AddToken(token, token_file + ":" + std::to_string(number), &auth.digests_));
    }
  }
  std::string_view rest = env_tokens;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view token = Trim(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    if (token.empty()) continue;
    SGALIGN_RETURN_IF_ERROR(AddToken(token, "SGALIGN_API_TOKENS", &auth.digests_));
  }
  return auth;
}

Status TokenAuthenticator::Check(std::string_view authorization) const {
  if (!enabled()) return Status::Ok();
  if (authorization.empty()) {
    return {StatusCode::kUnauthenticated,
            "missing credentials: send 'authorization: Bearer <token>'"};
  }
  constexpr std::string_view kScheme = "Bearer ";
  if (authorization.size() <= kScheme.size() ||
      authorization.substr(0, kScheme.size()) != kScheme) {
    return {StatusCode::kUnauthenticated, "the authorization value must be 'Bearer <token>'"};
  }
  // Exactly one token after exactly one space: no padding, no second word.
  const std::string_view token = authorization.substr(kScheme.size());
  if (token.find_first_of(" \t\r\n") != std::string_view::npos) {
    return {StatusCode::kUnauthenticated, "the authorization value must be 'Bearer <token>'"};
  }
  const std::string digest = Sha256Hex(token);
  if (!digests_.contains(digest)) return {StatusCode::kUnauthenticated, "invalid token"};
  return Status::Ok();
}

}  // namespace sgalign::service
