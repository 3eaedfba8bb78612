// RedisJobAdmission: the record, its idempotency key and the first task's stream entry written
// by one Lua script (redis_store_lua.h, kAdmitJob), so a crash or a lost connection leaves
// either all of them or none.
#include "service/redis/redis_job_admission.h"

#include "service/redis/redis_errors.h"
#include "service/redis/redis_keys.h"
#include "service/redis/redis_queue_lua.h"
#include "service/redis/redis_script.h"
#include "service/redis/redis_store_lua.h"
#include "service/redis/redis_stores.h"
#include "service/store/tenant.h"

namespace sgalign::redis {
namespace {

using service::CreateJobResult;
using service::JobRecord;

std::string Micros(service::WallTime t) {
  return std::to_string(
      std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count());
}

class RedisJobAdmission final : public service::JobAdmission {
 public:
  RedisJobAdmission(std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& queue,
                    service::JobStore& jobs)
      : pool_(std::move(pool)),
        queue_(queue),
        jobs_(jobs),
        keys_(pool_->config().key_prefix),
        admit_("job_admit", std::string(lua::kStorePrelude) + lua::kQueuePrelude + lua::kAdmitJob),
        find_orphans_("job_find_orphans",
                      std::string(lua::kStorePrelude) + lua::kQueuePrelude + lua::kFindOrphanJobs),
        reattach_("job_reattach_task",
                  std::string(lua::kStorePrelude) + lua::kQueuePrelude + lua::kReattachJobTask) {}

  StatusOr<CreateJobResult> Admit(JobRecord record, const service::TaskForJob& task_for) override {
    SGALIGN_ASSIGN_OR_RETURN(const std::string id, service::NewJobId());
    SGALIGN_ASSIGN_OR_RETURN(const std::string message_id, service::NewJobId());
    const service::QueueLane lane = service::LaneOf(record.kind);
    const std::int64_t limit = LaneDepthLimit(queue_, lane);
    StatusOr<RedisReply> reply = [&] {
      auto lease = pool_->Acquire();  // released before the record is read back
      return admit_.Run(
          *lease, {keys_.JobIndex()},
          {keys_.prefix(), id, std::to_string(static_cast<int>(record.kind)),
           service::IdempotencyIndexKey(record.tenant, record.idempotency_key),
           record.request_digest, record.request,
           record.deadline ? Micros(*record.deadline) : std::string(),
           std::to_string(std::max(0, record.progress.done)),
           std::to_string(std::max(0, record.progress.total)), message_id.substr(4), task_for(id),
           std::to_string(limit), std::string(service::TenantOrDefault(record.tenant))});
    }();
    if (!reply.ok()) return reply.status();
    if (reply->is_error()) {
      if (reply->ErrorCode() == "QUEUE_FULL") return QueueFullStatus(reply->str, lane, limit);
      return StatusFromErrorReply(*reply, "submit job");
    }
    if (!reply->is_array() || reply->elements.size() < 2 || reply->elements.size() > 3) {
      return Internal("submit job: unexpected reply {}", reply->Describe());
    }
    const bool created = reply->elements[0].AsString() == std::optional<std::string>("CREATED");
    const std::string job_id = reply->elements[1].AsString().value_or(id);
    if (reply->elements.size() == 3) {
      // The record as the script wrote it, before any worker could take the task.
      SGALIGN_ASSIGN_OR_RETURN(JobRecord admitted,
                               JobRecordFromHashReply(job_id, reply->elements[2]));
      return CreateJobResult{std::move(admitted), created};
    }
    SGALIGN_ASSIGN_OR_RETURN(JobRecord stored, jobs_.Get(job_id));
    return CreateJobResult{std::move(stored), created};
  }

  StatusOr<std::vector<std::string>> SweepOrphans(std::chrono::milliseconds grace,
                                                  const service::TaskForJob& task_for) override {
    const auto cutoff = service::WallClock::now() - grace;
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply found,
        find_orphans_.Run(*lease, {keys_.JobIndex()}, {keys_.prefix(), Micros(cutoff), "1000"}));
    if (found.is_error()) return StatusFromErrorReply(found, "find orphan jobs");
    std::vector<std::string> swept;
    for (const RedisReply& element : found.elements) {
      const std::optional<std::string> id = element.AsString();
      if (!id) continue;
      SGALIGN_ASSIGN_OR_RETURN(const std::string message_id, service::NewJobId());
      SGALIGN_ASSIGN_OR_RETURN(
          RedisReply done,
          reattach_.Run(*lease, {}, {keys_.prefix(), *id, message_id.substr(4), task_for(*id)}));
      if (done.is_error()) return StatusFromErrorReply(done, "re-enqueue orphan job");
      if (done.AsInteger().value_or(0) == 1) swept.push_back(*id);
    }
    return swept;
  }

 private:
  std::shared_ptr<RedisConnectionPool> pool_;
  const RedisQueueOptions queue_;
  service::JobStore& jobs_;
  const RedisKeys keys_;
  const RedisScript admit_;
  const RedisScript find_orphans_;
  const RedisScript reattach_;
};

}  // namespace

std::unique_ptr<service::JobAdmission> CreateRedisJobAdmission(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& queue,
    service::JobStore& jobs) {
  return std::make_unique<RedisJobAdmission>(std::move(pool), queue, jobs);
}

}  // namespace sgalign::redis
