// The Lua scripts of the Redis JobStore and SceneStore (redis_job_store.cpp,
// redis_scene_store.cpp). Each runs atomically on the Redis server; redis_keys.h has the layout.
//
// Job records are hashes; every change increments the field `version`. Times are the Redis
// server's clock (TIME), in microseconds for records and milliseconds for expiry indexes, so
// that all front ends and workers agree on them.
#pragma once

namespace sgalign::redis::lua {

inline constexpr const char* kStorePrelude = R"lua(
local function now_us()
  local t = redis.call('TIME')
  return tonumber(t[1]) * 1000000 + tonumber(t[2])
end
local function fmt(n) return string.format('%.0f', n) end
local function job_key(prefix, id) return prefix .. 'job:' .. id end
local state_names = {['1'] = 'queued', ['2'] = 'running', ['3'] = 'succeeded',
                     ['4'] = 'failed', ['5'] = 'cancelled'}
local function is_terminal(state) return state == '3' or state == '4' or state == '5' end
local function not_found(id)
  return redis.error_reply("NOT_FOUND job '" .. id .. "' not found")
end
-- The job an idempotency key already names: {'EXISTING', id}, a CONFLICT error when that job
-- was created for another request (digest), nil when the key names no live job.
local function idempotent_job(prefix, idem, digest)
  local existing = redis.call('GET', prefix .. 'idem:' .. idem)
  if not existing or redis.call('EXISTS', job_key(prefix, existing)) == 0 then return nil end
  if redis.call('HGET', job_key(prefix, existing), 'request_digest') ~= digest then
    return redis.error_reply("CONFLICT idempotency key '" .. idem .. "' was used for job " ..
                             existing .. " with a different request")
  end
  return {'EXISTING', existing}
end
-- Drops index entries of terminal jobs whose records expired (at most 1000 per call).
local function purge_expired_jobs(prefix, index, expiry)
  local gone = redis.call('ZRANGEBYSCORE', expiry, '-inf', fmt(math.floor(now_us() / 1000)),
                          'LIMIT', 0, 1000)
  for _, id in ipairs(gone) do
    if redis.call('EXISTS', job_key(prefix, id)) == 0 then redis.call('ZREM', index, id) end
    redis.call('ZREM', expiry, id)
  end
end
-- Drops scenes whose TTL passed from the scene index and the byte count (at most 1000 per call).
local function purge_expired_scenes(index, sizes, total)
  local gone = redis.call('ZRANGEBYSCORE', index, '-inf', fmt(math.floor(now_us() / 1000)),
                          'LIMIT', 0, 1000)
  for _, ref in ipairs(gone) do
    local size = tonumber(redis.call('HGET', sizes, ref) or '0')
    redis.call('HDEL', sizes, ref)
    redis.call('DECRBY', total, size)
    redis.call('ZREM', index, ref)
  end
end
)lua";

// KEYS: index. ARGV: prefix, job_id, kind, idempotency index key (service/store/tenant.h),
// request_digest, request, deadline_us, progress_done, progress_total, tenant.
// Returns {'CREATED', id} or {'EXISTING', id of the job the idempotency key names}.
// A resend of the same call (same job_id) finds its own record and answers CREATED again.
inline constexpr const char* kCreateJob = R"lua(
local index = KEYS[1]
local prefix, id, idem = ARGV[1], ARGV[2], ARGV[4]
local key = job_key(prefix, id)
if redis.call('EXISTS', key) == 1 then return {'CREATED', id} end
if idem ~= '' then
  local found = idempotent_job(prefix, idem, ARGV[5])
  if found then return found end
  redis.call('SET', prefix .. 'idem:' .. idem, id)
end
local now = fmt(now_us())
redis.call('HSET', key, 'kind', ARGV[3], 'state', '1', 'attempts', '0', 'error_code', '0',
           'error_message', '', 'progress_done', ARGV[8], 'progress_total', ARGV[9],
           'idempotency_key', idem, 'request_digest', ARGV[5], 'request', ARGV[6],
           'result', '', 'create_us', now, 'start_us', '', 'end_us', '', 'deadline_us', ARGV[7],
           'worker_id', '', 'version', '1', 'tenant', ARGV[10])
redis.call('ZADD', index, now, id)
return {'CREATED', id}
)lua";

// Job admission (service/queue/job_admission.h): kCreateJob and the queue's kEnqueue in one
// script, run with kStorePrelude and kQueuePrelude. KEYS: index.
// ARGV: prefix, job_id, kind, idempotency index key, request_digest, request, deadline_us,
// progress_done, progress_total, mid, payload, max_depth of the job's lane, tenant.
// Order: an existing job of the idempotency key is returned ({'EXISTING', id}: it was admitted
// with its task); a full lane (the kind's, redis_queue_lua.h) is refused (QUEUE_FULL) before
// anything is written; then the
// key, the record, the index entry and the stream entry are written together. The record's field
// task_mid names its first task's message (the orphan sweep below checks it still exists).
// Returns {'CREATED', id, HGETALL of the record as admitted} (a worker may start the job the
// moment the script ends, and the submit's answer is the job as it was accepted: QUEUED), or
// {'CREATED', id} for a resend of the same id, or {'EXISTING', id} for the idempotency key's.
inline constexpr const char* kAdmitJob = R"lua(
local index = KEYS[1]
local prefix, id, idem, mid = ARGV[1], ARGV[2], ARGV[4], ARGV[10]
local lane = kind_lane(ARGV[3])
local key = job_key(prefix, id)
if redis.call('EXISTS', key) == 1 then return {'CREATED', id} end
local idem_key = prefix .. 'idem:' .. idem
if idem ~= '' then
  local found = idempotent_job(prefix, idem, ARGV[5])
  if found then return found end
end
local depth = lane_depth(prefix, lane)
if depth >= tonumber(ARGV[12]) then return redis.error_reply('QUEUE_FULL ' .. depth) end
if idem ~= '' then redis.call('SET', idem_key, id) end
local now = fmt(now_us())
redis.call('HSET', key, 'kind', ARGV[3], 'state', '1', 'attempts', '0', 'error_code', '0',
           'error_message', '', 'progress_done', ARGV[8], 'progress_total', ARGV[9],
           'idempotency_key', idem, 'request_digest', ARGV[5], 'request', ARGV[6],
           'result', '', 'create_us', now, 'start_us', '', 'end_us', '', 'deadline_us', ARGV[7],
           'worker_id', '', 'version', '1', 'task_mid', mid, 'tenant', ARGV[13])
redis.call('ZADD', index, now, id)
local mkey = msg_key(prefix, mid)
redis.call('HSET', mkey, 'job_id', id, 'payload', ARGV[11], 'enqueue_ms', fmt(now_ms()),
           'deliveries', '0', 'entry', '')
add_entry(prefix, mid, lane)
return {'CREATED', id, redis.call('HGETALL', key)}
)lua";

// The orphan sweep, step 1 (run with kStorePrelude and kQueuePrelude). KEYS: index.
// ARGV: prefix, cutoff_us, batch. Looks at up to `batch` index entries created before cutoff_us,
// resuming after the last entry the previous call looked at (prefix .. 'sweep:cursor', a create
// time; wraps around at the end). Returns the ids of QUEUED records whose task message is gone
// (or that never named one).
inline constexpr const char* kFindOrphanJobs = R"lua(
local index = KEYS[1]
local prefix, cutoff, batch = ARGV[1], ARGV[2], tonumber(ARGV[3])
local cursor_key = prefix .. 'sweep:cursor'
local from = redis.call('GET', cursor_key) or '-inf'
if from ~= '-inf' then from = '(' .. from end
local entries = redis.call('ZRANGEBYSCORE', index, from, cutoff, 'WITHSCORES', 'LIMIT', 0, batch)
local orphans = {}
for i = 1, #entries, 2 do
  local id = entries[i]
  local m = redis.call('HMGET', job_key(prefix, id), 'state', 'task_mid')
  if m[1] == '1' and (not m[2] or m[2] == '' or
                      redis.call('EXISTS', msg_key(prefix, m[2])) == 0) then
    orphans[#orphans + 1] = id
  end
end
if #entries < 2 * batch then
  redis.call('DEL', cursor_key)
else
  redis.call('SET', cursor_key, entries[#entries])
end
return orphans
)lua";

// The orphan sweep, step 2 (with kStorePrelude and kQueuePrelude). No KEYS.
// ARGV: prefix, job_id, mid, payload. If the record is still QUEUED without a live task, enqueues
// `payload` as its new task in the lane of the job's kind (never refused for depth: the job was
// accepted) and names it in
// task_mid. Returns 1 when it enqueued, 0 when the record no longer needed it.
inline constexpr const char* kReattachJobTask = R"lua(
local prefix, id, mid = ARGV[1], ARGV[2], ARGV[3]
local key = job_key(prefix, id)
local m = redis.call('HMGET', key, 'state', 'task_mid', 'kind')
if m[1] ~= '1' then return 0 end
if m[2] and m[2] ~= '' and redis.call('EXISTS', msg_key(prefix, m[2])) == 1 then return 0 end
local mkey = msg_key(prefix, mid)
redis.call('HSET', mkey, 'job_id', id, 'payload', ARGV[4], 'enqueue_ms', fmt(now_ms()),
           'deliveries', '0', 'entry', '')
add_entry(prefix, mid, kind_lane(m[3]))
redis.call('HSET', key, 'task_mid', mid)
return 1
)lua";

// KEYS: index, expiry. ARGV: prefix, job_id. Removes the record, its parts and its
// idempotency key (if the key still names this job).
inline constexpr const char* kEraseJob = R"lua(
local prefix, id = ARGV[1], ARGV[2]
local key = job_key(prefix, id)
local idem = redis.call('HGET', key, 'idempotency_key')
if not idem then return not_found(id) end
if idem ~= '' and redis.call('GET', prefix .. 'idem:' .. idem) == id then
  redis.call('DEL', prefix .. 'idem:' .. idem)
end
redis.call('DEL', key, key .. ':parts')
redis.call('ZREM', KEYS[1], id)
redis.call('ZREM', KEYS[2], id)
return 'OK'
)lua";

// ARGV: prefix, job_id, worker_id. QUEUED/RUNNING -> RUNNING; returns the record (HGETALL).
inline constexpr const char* kMarkRunning = R"lua(
local prefix, id = ARGV[1], ARGV[2]
local key = job_key(prefix, id)
local state = redis.call('HGET', key, 'state')
if not state then return not_found(id) end
if is_terminal(state) then
  return redis.error_reply('TERMINAL job ' .. id .. ' is already ' .. state_names[state])
end
redis.call('HSET', key, 'state', '2', 'worker_id', ARGV[3])
redis.call('HINCRBY', key, 'attempts', 1)
if redis.call('HGET', key, 'start_us') == '' then
  redis.call('HSET', key, 'start_us', fmt(now_us()))
end
redis.call('HINCRBY', key, 'version', 1)
return redis.call('HGETALL', key)
)lua";

// ARGV: prefix, job_id. RUNNING -> QUEUED; any other state unchanged.
inline constexpr const char* kMarkQueued = R"lua(
local prefix, id = ARGV[1], ARGV[2]
local key = job_key(prefix, id)
local state = redis.call('HGET', key, 'state')
if not state then return not_found(id) end
if state == '2' then
  redis.call('HSET', key, 'state', '1')
  redis.call('HINCRBY', key, 'version', 1)
end
return 'OK'
)lua";

// ARGV: prefix, job_id, done, total. Keeps the maximum of done; total 0 keeps the stored one.
inline constexpr const char* kUpdateProgress = R"lua(
local prefix, id = ARGV[1], ARGV[2]
local key = job_key(prefix, id)
local m = redis.call('HMGET', key, 'state', 'progress_done', 'progress_total')
if not m[1] then return not_found(id) end
if is_terminal(m[1]) then return 'OK' end
local done = math.max(tonumber(m[2]) or 0, tonumber(ARGV[3]))
local total = tonumber(m[3]) or 0
if tonumber(ARGV[4]) > 0 then total = tonumber(ARGV[4]) end
if done ~= tonumber(m[2]) or total ~= tonumber(m[3]) then
  redis.call('HSET', key, 'progress_done', fmt(done), 'progress_total', fmt(total))
  redis.call('HINCRBY', key, 'version', 1)
end
return 'OK'
)lua";

// KEYS: expiry. ARGV: prefix, job_id, state, result, error_code, error_message, ttl_ms.
// The first terminal write wins: returns {'APPLIED' | 'UNCHANGED', HGETALL of the record}.
// A terminal record, its parts and its idempotency key expire ttl_ms later.
// Two counters in the record make the rule checkable from outside: `finishes`, the terminal
// writes applied (1 for every ended job; 2 or more would be a result stored twice), and
// `late_finishes`, the terminal writes refused because the job had ended already (a task run
// again after its worker was presumed dead, a cancel of an ended job, a resend after a lost
// reply). Neither changes `version`.
inline constexpr const char* kFinishJob = R"lua(
local prefix, id, state = ARGV[1], ARGV[2], ARGV[3]
local key = job_key(prefix, id)
local m = redis.call('HMGET', key, 'state', 'progress_total', 'idempotency_key')
if not m[1] then return not_found(id) end
if is_terminal(m[1]) then
  redis.call('HINCRBY', key, 'late_finishes', 1)
  return {'UNCHANGED', redis.call('HGETALL', key)}
end
local now = now_us()
if state == '3' then
  redis.call('HSET', key, 'result', ARGV[4], 'error_code', '0', 'error_message', '')
  if (tonumber(m[2]) or 0) > 0 then redis.call('HSET', key, 'progress_done', m[2]) end
else
  redis.call('HSET', key, 'result', '', 'error_code', ARGV[5], 'error_message', ARGV[6])
end
redis.call('HSET', key, 'state', state, 'end_us', fmt(now))
redis.call('HINCRBY', key, 'version', 1)
redis.call('HINCRBY', key, 'finishes', 1)
local ttl = ARGV[7]
redis.call('PEXPIRE', key, ttl)
redis.call('PEXPIRE', key .. ':parts', ttl)
if m[3] and m[3] ~= '' and redis.call('GET', prefix .. 'idem:' .. m[3]) == id then
  redis.call('PEXPIRE', prefix .. 'idem:' .. m[3], ttl)
end
redis.call('ZADD', KEYS[1], fmt(math.floor(now / 1000) + tonumber(ttl)), id)
return {'APPLIED', redis.call('HGETALL', key)}
)lua";

// ARGV: prefix, job_id, part_index, bytes. HSETNX keeps the first bytes of a part; returns the
// number of parts stored.
inline constexpr const char* kPutPart = R"lua(
local prefix, id = ARGV[1], ARGV[2]
local key = job_key(prefix, id)
local state = redis.call('HGET', key, 'state')
if not state then return not_found(id) end
if is_terminal(state) then
  return redis.error_reply('TERMINAL job ' .. id .. ' is already ' .. state_names[state])
end
redis.call('HSETNX', key .. ':parts', ARGV[3], ARGV[4])
return redis.call('HLEN', key .. ':parts')
)lua";

// ARGV: prefix, job_id. Returns HGETALL of the parts (NOT_FOUND for an unknown job).
inline constexpr const char* kGetParts = R"lua(
local key = job_key(ARGV[1], ARGV[2])
if redis.call('EXISTS', key) == 0 then return not_found(ARGV[2]) end
return redis.call('HGETALL', key .. ':parts')
)lua";

// KEYS: index, expiry. ARGV: prefix. The number of records held.
inline constexpr const char* kCountJobs = R"lua(
purge_expired_jobs(ARGV[1], KEYS[1], KEYS[2])
return redis.call('ZCARD', KEYS[1])
)lua";

// KEYS: index, expiry. ARGV: prefix, start_score ('+inf' or the create_us of the last job of the
// previous page), after_id ('' or that job's id), page_size, state filter ('' = any), kind
// filter ('' = any), scan_limit, tenant filter ('' = any; a record without a tenant is
// 'default's), then the summary field names.
// Newest first (score desc, id desc). Examines at most scan_limit index entries per call so a
// filtered listing never blocks Redis for long. Returns {next_score, next_id, n, then n times:
// id followed by the summary field values}; next_score '' = no more.
inline constexpr const char* kListJobs = R"lua(
local index, expiry = KEYS[1], KEYS[2]
local prefix, start, after_id = ARGV[1], ARGV[2], ARGV[3]
local page_size, want_state, want_kind = tonumber(ARGV[4]), ARGV[5], ARGV[6]
local scan_limit, want_tenant = tonumber(ARGV[7]), ARGV[8]
local fields = {}
for i = 9, #ARGV do fields[#fields + 1] = ARGV[i] end
local state_at, kind_at, tenant_at
for i, f in ipairs(fields) do
  if f == 'state' then state_at = i end
  if f == 'kind' then kind_at = i end
  if f == 'tenant' then tenant_at = i end
end
purge_expired_jobs(prefix, index, expiry)
local start_number = tonumber(start)
local found, gone = {}, {}
local examined, offset = 0, 0
local last_score, last_id = nil, nil
local more = true
while #found <= page_size and examined < scan_limit do
  local batch = redis.call('ZREVRANGEBYSCORE', index, start, '-inf', 'WITHSCORES', 'LIMIT',
                           offset, 200)
  if #batch == 0 then more = false break end
  offset = offset + #batch / 2
  for i = 1, #batch, 2 do
    local id, score = batch[i], batch[i + 1]
    local skip = after_id ~= '' and start_number ~= nil and tonumber(score) == start_number and
                 id >= after_id
    if not skip then
      examined = examined + 1
      last_score, last_id = score, id
      local values = redis.call('HMGET', job_key(prefix, id), unpack(fields))
      if not values[state_at] then
        gone[#gone + 1] = id
      elseif (want_state == '' or values[state_at] == want_state) and
             (want_kind == '' or values[kind_at] == want_kind) and
             (want_tenant == '' or (values[tenant_at] or 'default') == want_tenant) then
        found[#found + 1] = {id, score, values}
        if #found > page_size then break end
      end
      if examined >= scan_limit then break end
    end
  end
end
for _, id in ipairs(gone) do redis.call('ZREM', index, id) end
local out = {'', '', 0}
local n = math.min(#found, page_size)
if #found > page_size then
  out[1], out[2] = found[n][2], found[n][1]
elseif more and examined >= scan_limit and last_score then
  out[1], out[2] = last_score, last_id
end
out[3] = n
for i = 1, n do
  out[#out + 1] = found[i][1]
  for _, v in ipairs(found[i][3]) do out[#out + 1] = v or '' end
end
return out
)lua";

// KEYS: scene index, sizes, total. ARGV: prefix, ref, bytes, ttl_ms, max_bytes.
// Returns 1 if the scene is new, 0 if it was there (its TTL refreshed). STORE_FULL beyond
// max_bytes.
inline constexpr const char* kPutScene = R"lua(
local index, sizes, total = KEYS[1], KEYS[2], KEYS[3]
local key = ARGV[1] .. 'scene:' .. ARGV[2]
local ttl = tonumber(ARGV[4])
purge_expired_scenes(index, sizes, total)
local expires = fmt(math.floor(now_us() / 1000) + ttl)
if redis.call('EXISTS', key) == 1 then
  redis.call('PEXPIRE', key, ttl)
  redis.call('ZADD', index, expires, ARGV[2])
  return 0
end
local old = redis.call('HGET', sizes, ARGV[2])
if old then
  redis.call('DECRBY', total, old)
  redis.call('HDEL', sizes, ARGV[2])
end
local used = tonumber(redis.call('GET', total) or '0')
if used + #ARGV[3] > tonumber(ARGV[5]) then
  return redis.error_reply('STORE_FULL the scene store is full (' .. fmt(used) .. ' of ' ..
                           ARGV[5] .. ' bytes used)')
end
redis.call('SET', key, ARGV[3], 'PX', ttl)
redis.call('ZADD', index, expires, ARGV[2])
redis.call('HSET', sizes, ARGV[2], #ARGV[3])
redis.call('INCRBY', total, #ARGV[3])
return 1
)lua";

// KEYS: scene index. ARGV: prefix, ref, ttl_ms. The bytes (TTL refreshed: use keeps a scene
// alive), or false when unknown or expired.
inline constexpr const char* kGetScene = R"lua(
local key = ARGV[1] .. 'scene:' .. ARGV[2]
local bytes = redis.call('GET', key)
if not bytes then return false end
redis.call('PEXPIRE', key, ARGV[3])
redis.call('ZADD', KEYS[1], fmt(math.floor(now_us() / 1000) + tonumber(ARGV[3])), ARGV[2])
return bytes
)lua";

// KEYS: scene index. ARGV: prefix, scene_ref, ttl_ms. Restarts the TTL of a stored scene
// without reading it; returns 1, or 0 when it is not stored.
inline constexpr const char* kTouchScene = R"lua(
local key = ARGV[1] .. 'scene:' .. ARGV[2]
if redis.call('PEXPIRE', key, ARGV[3]) == 0 then return 0 end
redis.call('ZADD', KEYS[1], fmt(math.floor(now_us() / 1000) + tonumber(ARGV[3])), ARGV[2])
return 1
)lua";

// KEYS: scene index, sizes, total. Returns {scenes, bytes}.
inline constexpr const char* kSceneStats = R"lua(
purge_expired_scenes(KEYS[1], KEYS[2], KEYS[3])
return {redis.call('ZCARD', KEYS[1]), tonumber(redis.call('GET', KEYS[3]) or '0')}
)lua";

}  // namespace sgalign::redis::lua
