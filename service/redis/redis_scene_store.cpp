#include <algorithm>
#include <string>
#include <vector>

#include "service/redis/redis_errors.h"
#include "service/redis/redis_keys.h"
#include "service/redis/redis_script.h"
#include "service/redis/redis_store_lua.h"
#include "service/redis/redis_stores.h"

namespace sgalign::redis {
namespace {

class RedisSceneStore final : public service::SceneStore {
 public:
  RedisSceneStore(std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options)
      : pool_(std::move(pool)),
        options_(options),
        keys_(pool_->config().key_prefix),
        put_("scene_put", std::string(lua::kStorePrelude) + lua::kPutScene),
        get_("scene_get", std::string(lua::kStorePrelude) + lua::kGetScene),
        touch_("scene_touch", std::string(lua::kStorePrelude) + lua::kTouchScene),
        stats_("scene_stats", std::string(lua::kStorePrelude) + lua::kSceneStats) {}

  StatusOr<bool> Put(const std::string& scene_ref, std::string bytes) override {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        put_.Run(*lease, {keys_.SceneIndex(), keys_.SceneSizes(), keys_.SceneTotalBytes()},
                 {keys_.prefix(), scene_ref, std::move(bytes), std::to_string(TtlMillis()),
                  std::to_string(options_.max_scene_bytes)}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "store scene");
    return reply.AsInteger().value_or(0) == 1;
  }

  StatusOr<std::string> Get(const std::string& scene_ref) override {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             get_.Run(*lease, {keys_.SceneIndex()},
                                      {keys_.prefix(), scene_ref, std::to_string(TtlMillis())}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "get scene");
    if (reply.is_nil()) {
      return NotFound("scene '{}' not found (never uploaded, or expired)", scene_ref);
    }
    return std::move(reply.str);
  }

  StatusOr<bool> Contains(const std::string& scene_ref) override {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, lease->Call({"EXISTS", keys_.Scene(scene_ref)}));
    return reply.AsInteger().value_or(0) == 1;
  }

  StatusOr<bool> Touch(const std::string& scene_ref) override {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             touch_.Run(*lease, {keys_.SceneIndex()},
                                        {keys_.prefix(), scene_ref, std::to_string(TtlMillis())}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "touch scene");
    return reply.AsInteger().value_or(0) == 1;
  }

  StatusOr<service::SceneStoreStats> Stats() override {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        stats_.Run(*lease, {keys_.SceneIndex(), keys_.SceneSizes(), keys_.SceneTotalBytes()}, {}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "scene stats");
    if (!reply.is_array() || reply.elements.size() != 2) {
      return Internal("scene stats: unexpected reply {}", reply.Describe());
    }
    return service::SceneStoreStats{reply.elements[0].AsInteger().value_or(0),
                                    reply.elements[1].AsInteger().value_or(0)};
  }

 private:
  std::int64_t TtlMillis() const {
    return std::max<std::int64_t>(
        1, std::chrono::duration_cast<std::chrono::milliseconds>(options_.scene_ttl).count());
  }

  std::shared_ptr<RedisConnectionPool> pool_;
  const RedisStoreOptions options_;
  const RedisKeys keys_;
  const RedisScript put_;
  const RedisScript get_;
  const RedisScript touch_;
  const RedisScript stats_;
};

}  // namespace

StatusOr<std::unique_ptr<service::SceneStore>> CreateRedisSceneStore(
    std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options) {
  if (pool == nullptr) return InvalidArgument("CreateRedisSceneStore: no connection pool");
  if (options.scene_ttl.count() <= 0) {
    return InvalidArgument("redis store: scene_ttl must be positive");
  }
  return std::unique_ptr<service::SceneStore>(new RedisSceneStore(std::move(pool), options));
}

}  // namespace sgalign::redis
