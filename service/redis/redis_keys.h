// The key layout of the Redis backend in one place (docs/redis-backend.md describes it).
// Every key starts with RedisConfig::key_prefix (P below):
//
//   P queue               stream (bulk lane): one entry per deliverable or in-flight message
//                         {mid}; consumer group "workers"
//   P queue:priority      stream (priority lane): the same for align/overlap/register tasks
//   P queue:msg:<mid>     hash: the message {job_id, payload, enqueue_ms, deliveries, entry,
//                         entry_lane, lane}
//   P queue:delayed       sorted set: mid -> due time (ms); released / delayed bulk messages
//   P queue:priority:delayed   the same for the priority lane
//   P queue:claim_cursor  string: where the next XAUTOCLAIM scan of the bulk pending list
//                         starts; P queue:priority:claim_cursor the priority one's
//   P queue:priority_streak    string: priority deliveries since the last bulk one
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
  // The priority lane (redis_queue_lua.h); the keys above are the bulk lane's.
  std::string PriorityQueue() const { return prefix_ + "queue:priority"; }
  std::string PriorityQueueDelayed() const { return prefix_ + "queue:priority:delayed"; }
  std::string PriorityClaimCursor() const { return prefix_ + "queue:priority:claim_cursor"; }
  std::string PriorityStreak() const { return prefix_ + "queue:priority_streak"; }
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
