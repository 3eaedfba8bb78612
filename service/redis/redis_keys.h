// The key layout of the Redis backend in one place (docs/redis-backend.md describes it).
// Every key starts with RedisConfig::key_prefix (P below):
//
//   P queue               stream: one entry per deliverable or in-flight message {mid}
//                         consumer group "workers"
//   P queue:msg:<mid>     hash: the message {job_id, payload, enqueue_ms, deliveries, entry}
//   P queue:delayed       sorted set: mid -> due time (ms); released / delayed messages
//   P queue:claim_cursor  string: where the next XAUTOCLAIM scan of the pending list starts
//   P queue:dead          stream: dead letters {job_id, payload, delivery_count, reason...}
//   P job:<id>            hash: the job record (request, result and tenant included)
//   P job:<id>:parts      hash: part index -> part result bytes (mosaic pairs)
//   P idem:<key>          string: idempotency index key (service/store/tenant.h) -> job id
//   P jobs                sorted set: job id -> create time (us), the listing index
//   P jobs:expiry         sorted set: job id -> expiry time (ms) of terminal jobs
//   P scene:<key>         string: the serialized scene, with a TTL; key = SceneStoreKey(tenant,
//   ref) P scenes              sorted set: scene ref -> expiry time (ms) P scenes:size hash: scene
//   ref -> bytes;  P scenes:total_bytes  string: their sum
//
// The Lua scripts build the per-message/per-job keys from the prefix they are passed, so the
// backend needs one Redis (or one Redis Cluster slot); it is not written for Redis Cluster.
#pragma once

#include <string>

namespace sgalign::redis {

inline constexpr const char* kConsumerGroup = "workers";

class RedisKeys {
 public:
  explicit RedisKeys(std::string prefix) : prefix_(std::move(prefix)) {}

  const std::string& prefix() const { return prefix_; }
  std::string Queue() const { return prefix_ + "queue"; }
  std::string QueueMessage(const std::string& mid) const { return prefix_ + "queue:msg:" + mid; }
  std::string QueueDelayed() const { return prefix_ + "queue:delayed"; }
  std::string QueueClaimCursor() const { return prefix_ + "queue:claim_cursor"; }
  std::string DeadLetters() const { return prefix_ + "queue:dead"; }
  std::string Job(const std::string& id) const { return prefix_ + "job:" + id; }
  std::string JobParts(const std::string& id) const { return prefix_ + "job:" + id + ":parts"; }
  std::string Idempotency(const std::string& key) const { return prefix_ + "idem:" + key; }
  std::string JobIndex() const { return prefix_ + "jobs"; }
  std::string JobExpiry() const { return prefix_ + "jobs:expiry"; }
  std::string Scene(const std::string& ref) const { return prefix_ + "scene:" + ref; }
  std::string SceneIndex() const { return prefix_ + "scenes"; }
  std::string SceneSizes() const { return prefix_ + "scenes:size"; }
  std::string SceneTotalBytes() const { return prefix_ + "scenes:total_bytes"; }

 private:
  std::string prefix_;
};

}  // namespace sgalign::redis
