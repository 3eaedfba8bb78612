#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "service/queue/job_admission.h"
#include "service/redis/redis_errors.h"
#include "service/redis/redis_keys.h"
#include "service/redis/redis_script.h"
#include "service/redis/redis_store_lua.h"
#include "service/redis/redis_stores.h"
#include "service/store/tenant.h"

namespace sgalign::redis {
namespace {

using service::CreateJobResult;
using service::FinishResult;
using service::JobKind;
using service::JobListFilter;
using service::JobListPage;
using service::JobOutcome;
using service::JobRecord;
using service::JobState;
using service::WallClock;
using service::WallTime;

std::string Micros(WallTime t) {
  return std::to_string(
      std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count());
}

WallTime FromMicros(std::int64_t us) {
  return WallTime(std::chrono::duration_cast<WallClock::duration>(std::chrono::microseconds(us)));
}

std::string WithStorePrelude(const char* body) { return std::string(lua::kStorePrelude) + body; }

// Record fields without the (large) request and result: what List() returns.
const std::vector<std::string>& SummaryFields() {
  static const std::vector<std::string> fields = {
      "kind",           "state",         "attempts",       "error_code",
      "error_message",  "progress_done", "progress_total", "idempotency_key",
      "request_digest", "create_us",     "start_us",       "end_us",
      "deadline_us",    "worker_id",     "version",        "tenant"};
  return fields;
}

using FieldMap = std::unordered_map<std::string, std::string>;

StatusOr<FieldMap> FieldsFromFlatArray(const RedisReply& reply) {
  if (!reply.is_array() || reply.elements.size() % 2 != 0) {
    return Internal("job record: unexpected reply {}", reply.Describe());
  }
  FieldMap fields;
  for (std::size_t i = 0; i + 1 < reply.elements.size(); i += 2) {
    fields[reply.elements[i].AsString().value_or("")] =
        reply.elements[i + 1].AsString().value_or("");
  }
  return fields;
}

StatusOr<JobRecord> RecordFromFields(const std::string& job_id, const FieldMap& fields) {
  const auto text = [&](const char* name) -> std::string {
    auto it = fields.find(name);
    return it == fields.end() ? std::string() : it->second;
  };
  const auto number = [&](const char* name) -> std::int64_t {
    return ParseInt64(text(name)).value_or(0);
  };
  const auto time = [&](const char* name) -> std::optional<WallTime> {
    auto us = ParseInt64(text(name));
    if (!us) return std::nullopt;
    return FromMicros(*us);
  };
  JobRecord record;
  record.job_id = job_id;
  const auto kind = static_cast<int>(number("kind"));
  const auto state = static_cast<int>(number("state"));
  if (!service::IsValidJobKind(kind) || !service::IsValidJobState(state)) {
    return DataLoss("job {}: stored record has kind {} state {}", job_id, kind, state);
  }
  record.kind = static_cast<JobKind>(kind);
  record.state = static_cast<JobState>(state);
  record.attempts = static_cast<std::int32_t>(number("attempts"));
  const auto code = number("error_code");
  if (code != 0) {
    record.error =
        Status(code >= 1 && code <= 16 ? static_cast<StatusCode>(code) : StatusCode::kUnknown,
               text("error_message"));
  }
  record.progress.done = static_cast<std::int32_t>(number("progress_done"));
  record.progress.total = static_cast<std::int32_t>(number("progress_total"));
  record.tenant = std::string(service::TenantOrDefault(text("tenant")));
  // The stored key is the tenant's index key (service/store/tenant.h).
  record.idempotency_key =
      service::IdempotencyKeyOfIndexKey(record.tenant, text("idempotency_key"));
  record.request_digest = text("request_digest");
  record.request = text("request");
  record.result = text("result");
  record.create_time = time("create_us").value_or(WallTime{});
  record.start_time = time("start_us");
  record.end_time = time("end_us");
  record.deadline = time("deadline_us");
  record.worker_id = text("worker_id");
  record.version = static_cast<std::uint64_t>(number("version"));
  return record;
}

// Page tokens are "<create time us>:<job id>" of the last job of the previous page.
bool ParsePageToken(const std::string& token, std::string* score, std::string* id) {
  const auto colon = token.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= token.size()) return false;
  if (!ParseInt64(std::string_view(token).substr(0, colon))) return false;
  *score = token.substr(0, colon);
  *id = token.substr(colon + 1);
  return true;
}

class RedisJobStore final : public service::JobStore {
 public:
  RedisJobStore(std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options)
      : pool_(std::move(pool)),
        options_(options),
        keys_(pool_->config().key_prefix),
        create_("job_create", WithStorePrelude(lua::kCreateJob)),
        erase_("job_erase", WithStorePrelude(lua::kEraseJob)),
        mark_running_("job_mark_running", WithStorePrelude(lua::kMarkRunning)),
        mark_queued_("job_mark_queued", WithStorePrelude(lua::kMarkQueued)),
        update_progress_("job_update_progress", WithStorePrelude(lua::kUpdateProgress)),
        finish_("job_finish", WithStorePrelude(lua::kFinishJob)),
        put_part_("job_put_part", WithStorePrelude(lua::kPutPart)),
        get_parts_("job_get_parts", WithStorePrelude(lua::kGetParts)),
        count_("job_count", WithStorePrelude(lua::kCountJobs)),
        list_("job_list", WithStorePrelude(lua::kListJobs)) {}

  StatusOr<CreateJobResult> Create(JobRecord record) override {
    SGALIGN_ASSIGN_OR_RETURN(const std::string id, service::NewJobId());
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply, Run(create_, {keys_.JobIndex()},
                              {keys_.prefix(), id, std::to_string(static_cast<int>(record.kind)),
                               service::IdempotencyIndexKey(record.tenant, record.idempotency_key),
                               record.request_digest, record.request,
                               record.deadline ? Micros(*record.deadline) : std::string(),
                               std::to_string(std::max(0, record.progress.done)),
                               std::to_string(std::max(0, record.progress.total)),
                               std::string(service::TenantOrDefault(record.tenant))}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "create job");
    if (!reply.is_array() || reply.elements.size() != 2) {
      return Internal("create job: unexpected reply {}", reply.Describe());
    }
    const bool created = reply.elements[0].AsString() == std::optional<std::string>("CREATED");
    const std::string job_id = reply.elements[1].AsString().value_or(id);
    SGALIGN_ASSIGN_OR_RETURN(JobRecord stored, Get(job_id));
    return CreateJobResult{std::move(stored), created};
  }

  Status Erase(const std::string& job_id) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Run(erase_, {keys_.JobIndex(), keys_.JobExpiry()},
                                                   {keys_.prefix(), job_id}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "erase job");
    NotifyChanged(job_id);
    return Status::Ok();
  }

  StatusOr<JobRecord> Get(const std::string& job_id) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Call({"HGETALL", keys_.Job(job_id)}));
    return JobRecordFromHashReply(job_id, reply);
  }

  StatusOr<JobListPage> List(const JobListFilter& filter) override {
    const int page_size = std::clamp(filter.page_size, 1, 1000);
    std::string start = "+inf";
    std::string after_id;
    if (!filter.page_token.empty() && !ParsePageToken(filter.page_token, &start, &after_id)) {
      return InvalidArgument("malformed page token '{}'", filter.page_token);
    }
    std::vector<std::string> args = {
        keys_.prefix(),
        start,
        after_id,
        std::to_string(page_size),
        filter.state ? std::to_string(static_cast<int>(*filter.state)) : std::string(),
        filter.kind ? std::to_string(static_cast<int>(*filter.kind)) : std::string(),
        std::to_string(std::max(1, options_.list_scan_limit)),
        filter.tenant ? std::string(service::TenantOrDefault(*filter.tenant)) : std::string()};
    const std::vector<std::string>& fields = SummaryFields();
    args.insert(args.end(), fields.begin(), fields.end());
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(list_, {keys_.JobIndex(), keys_.JobExpiry()}, args));
    if (reply.is_error()) return StatusFromErrorReply(reply, "list jobs");
    const std::size_t stride = 1 + fields.size();
    if (!reply.is_array() || reply.elements.size() < 3) {
      return Internal("list jobs: unexpected reply {}", reply.Describe());
    }
    const auto n = static_cast<std::size_t>(reply.elements[2].AsInteger().value_or(0));
    if (reply.elements.size() != 3 + n * stride) {
      return Internal("list jobs: reply of {} elements for {} jobs", reply.elements.size(), n);
    }
    JobListPage page;
    const std::string next_score = reply.elements[0].AsString().value_or("");
    if (!next_score.empty()) {
      page.next_page_token =
          fmt::format("{}:{}", next_score, reply.elements[1].AsString().value_or(""));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t base = 3 + i * stride;
      const std::string id = reply.elements[base].AsString().value_or("");
      FieldMap values;
      for (std::size_t f = 0; f < fields.size(); ++f) {
        values[fields[f]] = reply.elements[base + 1 + f].AsString().value_or("");
      }
      SGALIGN_ASSIGN_OR_RETURN(JobRecord record, RecordFromFields(id, values));
      page.jobs.push_back(std::move(record));
    }
    return page;
  }

  StatusOr<JobRecord> MarkRunning(const std::string& job_id,
                                  const std::string& worker_id) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(mark_running_, {}, {keys_.prefix(), job_id, worker_id}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "mark running");
    NotifyChanged(job_id);
    SGALIGN_ASSIGN_OR_RETURN(FieldMap fields, FieldsFromFlatArray(reply));
    return RecordFromFields(job_id, fields);
  }

  Status MarkQueued(const std::string& job_id) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Run(mark_queued_, {}, {keys_.prefix(), job_id}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "mark queued");
    NotifyChanged(job_id);
    return Status::Ok();
  }

  Status UpdateProgress(const std::string& job_id, std::int32_t done, std::int32_t total) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Run(update_progress_, {},
                                                   {keys_.prefix(), job_id, std::to_string(done),
                                                    std::to_string(total)}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "update progress");
    NotifyChanged(job_id);
    return Status::Ok();
  }

  StatusOr<FinishResult> Finish(const std::string& job_id, const JobOutcome& outcome) override {
    if (!service::IsTerminal(outcome.state)) {
      return InvalidArgument("Finish() needs a terminal state, got {}",
                             service::JobStateName(outcome.state));
    }
    const bool succeeded = outcome.state == JobState::kSucceeded;
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(finish_, {keys_.JobExpiry()},
            {keys_.prefix(), job_id, std::to_string(static_cast<int>(outcome.state)),
             succeeded ? outcome.result : std::string(),
             std::to_string(succeeded ? 0 : static_cast<int>(outcome.error.code())),
             succeeded ? std::string() : outcome.error.message(),
             std::to_string(TtlMillis(options_.result_ttl))}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "finish job");
    if (!reply.is_array() || reply.elements.size() != 2) {
      return Internal("finish job: unexpected reply {}", reply.Describe());
    }
    SGALIGN_ASSIGN_OR_RETURN(FieldMap fields, FieldsFromFlatArray(reply.elements[1]));
    SGALIGN_ASSIGN_OR_RETURN(JobRecord record, RecordFromFields(job_id, fields));
    const bool applied = reply.elements[0].AsString() == std::optional<std::string>("APPLIED");
    if (applied) NotifyChanged(job_id);
    return FinishResult{std::move(record), applied};
  }

  StatusOr<JobRecord> Cancel(const std::string& job_id) override {
    JobOutcome outcome;
    outcome.state = JobState::kCancelled;
    outcome.error = Status(StatusCode::kCancelled, "cancelled by client");
    SGALIGN_ASSIGN_OR_RETURN(FinishResult finished, Finish(job_id, outcome));
    return std::move(finished.record);
  }

  StatusOr<JobRecord> WaitForChange(const std::string& job_id, std::uint64_t known_version,
                                    std::chrono::milliseconds timeout) override {
    const auto until = std::chrono::steady_clock::now() + timeout;
    auto interval = options_.wait_poll_initial;
    for (;;) {
      SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Call({"HGET", keys_.Job(job_id), "version"}));
      if (reply.is_nil()) {
        return NotFound("job '{}' not found (never submitted, or its result expired)", job_id);
      }
      const auto version = static_cast<std::uint64_t>(reply.AsInteger().value_or(0));
      const auto now = std::chrono::steady_clock::now();
      if (version > known_version || now >= until) return Get(job_id);
      std::this_thread::sleep_for(
          std::min<std::chrono::steady_clock::duration>(interval, until - now));
      interval = std::min(interval * 2, options_.wait_poll_max);
    }
  }

  StatusOr<std::int32_t> PutPartResult(const std::string& job_id, std::int32_t part_index,
                                       std::string bytes) override {
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(put_part_, {}, {keys_.prefix(), job_id, std::to_string(part_index), std::move(bytes)}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "put part result");
    return static_cast<std::int32_t>(reply.AsInteger().value_or(0));
  }

  StatusOr<std::map<std::int32_t, std::string>> GetPartResults(const std::string& job_id) override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Run(get_parts_, {}, {keys_.prefix(), job_id}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "get part results");
    if (!reply.is_array() || reply.elements.size() % 2 != 0) {
      return Internal("get part results: unexpected reply {}", reply.Describe());
    }
    std::map<std::int32_t, std::string> parts;
    for (std::size_t i = 0; i + 1 < reply.elements.size(); i += 2) {
      auto index = reply.elements[i].AsInteger();
      if (!index) return DataLoss("job {}: part index '{}'", job_id, reply.elements[i].str);
      parts.emplace(static_cast<std::int32_t>(*index),
                    reply.elements[i + 1].AsString().value_or(""));
    }
    return parts;
  }

  StatusOr<std::int64_t> Count() override {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(count_, {keys_.JobIndex(), keys_.JobExpiry()}, {keys_.prefix()}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "count jobs");
    return reply.AsInteger().value_or(0);
  }

 private:
  static std::int64_t TtlMillis(std::chrono::seconds ttl) {
    return std::max<std::int64_t>(
        1, std::chrono::duration_cast<std::chrono::milliseconds>(ttl).count());
  }

  StatusOr<RedisReply> Run(const RedisScript& script, const std::vector<std::string>& keys,
                           const std::vector<std::string>& args) {
    auto lease = pool_->Acquire();
    return script.Run(*lease, keys, args);
  }

  StatusOr<RedisReply> Call(const std::vector<std::string>& args) {
    auto lease = pool_->Acquire();
    return lease->Call(args);
  }

  std::shared_ptr<RedisConnectionPool> pool_;
  const RedisStoreOptions options_;
  const RedisKeys keys_;
  const RedisScript create_;
  const RedisScript erase_;
  const RedisScript mark_running_;
  const RedisScript mark_queued_;
  const RedisScript update_progress_;
  const RedisScript finish_;
  const RedisScript put_part_;
  const RedisScript get_parts_;
  const RedisScript count_;
  const RedisScript list_;
};

}  // namespace

StatusOr<JobRecord> JobRecordFromHashReply(const std::string& job_id, const RedisReply& reply) {
  if (reply.is_array() && reply.elements.empty()) {
    return NotFound("job '{}' not found (never submitted, or its result expired)", job_id);
  }
  SGALIGN_ASSIGN_OR_RETURN(FieldMap fields, FieldsFromFlatArray(reply));
  return RecordFromFields(job_id, fields);
}

StatusOr<std::unique_ptr<service::JobStore>> CreateRedisJobStore(
    std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options) {
  if (pool == nullptr) return InvalidArgument("CreateRedisJobStore: no connection pool");
  if (options.result_ttl.count() <= 0) {
    return InvalidArgument("redis store: result_ttl must be positive");
  }
  return std::unique_ptr<service::JobStore>(new RedisJobStore(std::move(pool), options));
}

}  // namespace sgalign::redis
