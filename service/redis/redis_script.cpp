#include "service/redis/redis_script.h"

namespace sgalign::redis {

StatusOr<std::string> RedisScript::Load(RedisConnection& connection) const {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call({"SCRIPT", "LOAD", source_}));
  std::optional<std::string> sha1 = reply.AsString();
  if (!sha1) return Internal("redis script {}: SCRIPT LOAD answered {}", name_, reply.Describe());
  std::lock_guard lock(mutex_);
  sha1_ = *sha1;
  return *sha1;
}

StatusOr<RedisReply> RedisScript::Run(RedisConnection& connection,
                                      const std::vector<std::string>& keys,
                                      const std::vector<std::string>& args) const {
  std::string sha1;
  {
    std::lock_guard lock(mutex_);
    sha1 = sha1_;
  }
  if (sha1.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(sha1, Load(connection));
  }
  std::vector<std::string> command;
  command.reserve(3 + keys.size() + args.size());
  command.insert(command.end(), {"EVALSHA", sha1, std::to_string(keys.size())});
  command.insert(command.end(), keys.begin(), keys.end());
  command.insert(command.end(), args.begin(), args.end());

  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Command(command));
  if (reply.is_error() && reply.ErrorCode() == "NOSCRIPT") {
    // Redis restarted (or SCRIPT FLUSH): load again and repeat once.
    SGALIGN_ASSIGN_OR_RETURN(command[1], Load(connection));
    SGALIGN_ASSIGN_OR_RETURN(reply, connection.Command(command));
  }
  if (reply.is_error() && reply.ErrorCode() == "ERR" &&
      reply.str.find("OOM command not allowed") != std::string::npos) {
    return ResourceExhausted("redis script {}: out of memory ({})", name_, reply.str);
  }
  if (reply.is_error() && reply.ErrorCode() == "ERR") {
    return Internal("redis script {}: {}", name_, reply.str);
  }
  return reply;
}

}  // namespace sgalign::redis
