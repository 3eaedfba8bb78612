// The Lua scripts of RedisJobQueue (redis_job_queue.cpp). Each runs atomically on the Redis
// server; docs/redis-backend.md explains the data layout they share (redis_keys.h).
//
// A delivery is named by (stream entry id, message id, delivery number, lane of the entry's
// stream); a script that acts on a delivery (release, dead-letter, touch) first checks that it
// is still the current one: the message's hash points at that entry of that stream, its delivery
// counter has not moved on, and the entry is still in the group's pending list. A stale delivery
// gets NOT_FOUND and changes nothing.
#pragma once

namespace sgalign::redis::lua {

// Helpers prepended to every queue script (and to the admission scripts, redis_store_lua.h).
//
// Lanes (service/queue/job_queue.h): lane 'p' (priority: align, overlap, register, localize,
// changes) has the
// stream P queue:priority and the delayed set P queue:priority:delayed; lane 'b' (bulk: mosaics
// and their pair and combine tasks) keeps the keys of the single stream that came before lanes,
// P queue and P queue:delayed, so entries written then are still read. A message carries its
// lane (field `lane`) and the lane of the stream its current entry is in (`entry_lane`); a
// message written before lanes has neither: its lane is its job's kind's, and its entry is in
// P queue.
inline constexpr const char* kQueuePrelude = R"lua(
local function now_ms()
  local t = redis.call('TIME')
  return tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000)
end
local function fmt(n) return string.format('%.0f', n) end
local function msg_key(prefix, mid) return prefix .. 'queue:msg:' .. mid end
local function lane_stream(prefix, lane)
  if lane == 'p' then return prefix .. 'queue:priority' end
  return prefix .. 'queue'
end
local function lane_delayed(prefix, lane)
  if lane == 'p' then return prefix .. 'queue:priority:delayed' end
  return prefix .. 'queue:delayed'
end
-- The lane of a job kind (JobKind, service/job_record.h: 4 is kMosaic).
local function kind_lane(kind)
  if kind and kind ~= '4' then return 'p' end
  return 'b'
end
-- The lane of message mid; one written before lanes takes its job's.
local function message_lane(prefix, mid)
  local m = redis.call('HMGET', msg_key(prefix, mid), 'lane', 'job_id')
  if m[1] == 'p' or m[1] == 'b' then return m[1] end
  if not m[2] then return 'b' end
  return kind_lane(redis.call('HGET', prefix .. 'job:' .. m[2], 'kind'))
end
-- Lane-tasks waiting, in flight or delayed: what the lane's depth budget is checked against.
local function lane_depth(prefix, lane)
  return redis.call('XLEN', lane_stream(prefix, lane)) +
         redis.call('ZCARD', lane_delayed(prefix, lane))
end
-- A new stream entry for message mid in its lane's stream.
local function add_entry(prefix, mid, lane)
  local entry = redis.call('XADD', lane_stream(prefix, lane), '*', 'mid', mid)
  redis.call('HSET', msg_key(prefix, mid), 'entry', entry, 'entry_lane', lane, 'lane', lane)
end
-- The consumer holding (entry in the stream of entry_lane, deliveries) of message mid, or nil
-- when that delivery is stale.
local function current_holder(group, prefix, entry, entry_lane, mid, deliveries)
  local m = redis.call('HMGET', msg_key(prefix, mid), 'entry', 'deliveries', 'entry_lane')
  if not m[1] or m[1] ~= entry or m[2] ~= deliveries or (m[3] or 'b') ~= entry_lane then
    return nil
  end
  local p = redis.call('XPENDING', lane_stream(prefix, entry_lane), group, entry, entry, 1)
  if #p == 0 then return nil end
  return p[1][2]
end
)lua";

// ARGV: prefix, mid, job_id, payload, delay_ms, exempt (0/1), max_depth of the lane, lane.
// The depth check of the message's lane and the add are one step, so concurrent front ends
// never overshoot a lane's budget. A repeated call with the same mid (a resend after a lost
// reply) adds nothing.
inline constexpr const char* kEnqueue = R"lua(
local prefix, mid, lane = ARGV[1], ARGV[2], ARGV[8]
local key = msg_key(prefix, mid)
if redis.call('EXISTS', key) == 1 then return 'OK' end
if ARGV[6] ~= '1' then
  local depth = lane_depth(prefix, lane)
  if depth >= tonumber(ARGV[7]) then return redis.error_reply('QUEUE_FULL ' .. depth) end
end
local now = now_ms()
redis.call('HSET', key, 'job_id', ARGV[3], 'payload', ARGV[4], 'enqueue_ms', fmt(now),
           'deliveries', '0', 'entry', '', 'entry_lane', lane, 'lane', lane)
local delay = tonumber(ARGV[5])
if delay > 0 then
  redis.call('ZADD', lane_delayed(prefix, lane), fmt(now + delay), mid)
else
  add_entry(prefix, mid, lane)
end
return 'OK'
)lua";

// ARGV: prefix, group, consumer, visibility_ms, priority_burst.
// Moves due delayed messages into their lane's stream, then takes a message from the priority
// lane, or from the bulk lane when the priority lane has none or has had priority_burst
// deliveries in a row (the count is kept in P queue:priority_streak). In each lane it takes a
// message whose delivery outlived the visibility timeout (XAUTOCLAIM, resuming the scan of the
// pending list where the last call stopped) before a new one (XREADGROUP).
// Returns {entry id, mid, delivery number, job_id, payload, enqueue_ms, entry lane}, or, when
// there is nothing to take, {last priority entry id, last bulk entry id}: a blocking XREAD after
// those ids wakes on the next entry added to either lane.
inline constexpr const char* kDequeue = R"lua(
local prefix, group, consumer, visibility = ARGV[1], ARGV[2], ARGV[3], ARGV[4]
local burst = tonumber(ARGV[5])
local streak_key = prefix .. 'queue:priority_streak'

-- Returns the reply and the message's lane, or nil for an entry whose message is gone.
local function deliver(entry_lane, id, fields)
  local mid = nil
  fields = fields or {}
  for i = 1, #fields, 2 do if fields[i] == 'mid' then mid = fields[i + 1] end end
  if not mid or redis.call('EXISTS', msg_key(prefix, mid)) == 0 then
    -- An entry whose message was acknowledged through another delivery: drop it.
    local stream = lane_stream(prefix, entry_lane)
    redis.call('XACK', stream, group, id)
    redis.call('XDEL', stream, id)
    return nil
  end
  local key = msg_key(prefix, mid)
  local lane = message_lane(prefix, mid)
  local n = redis.call('HINCRBY', key, 'deliveries', 1)
  redis.call('HSET', key, 'entry', id, 'entry_lane', entry_lane, 'lane', lane)
  local m = redis.call('HMGET', key, 'job_id', 'payload', 'enqueue_ms')
  return {id, mid, fmt(n), m[1] or '', m[2] or '', m[3] or '0', entry_lane}, lane
end

local function take(lane)
  local stream = lane_stream(prefix, lane)
  local cursor_key = prefix .. 'queue:claim_cursor'
  if lane == 'p' then cursor_key = prefix .. 'queue:priority:claim_cursor' end
  for _ = 1, 4 do
    local cursor = redis.call('GET', cursor_key) or '0-0'
    local claimed = redis.call('XAUTOCLAIM', stream, group, consumer, visibility, cursor,
                               'COUNT', 1)
    redis.call('SET', cursor_key, claimed[1])
    for _, e in ipairs(claimed[2]) do
      local m, l = deliver(lane, e[1], e[2])
      if m then return m, l end
    end
    if claimed[1] == '0-0' then break end
  end
  for _ = 1, 4 do
    local r = redis.call('XREADGROUP', 'GROUP', group, consumer, 'COUNT', 1, 'STREAMS', stream,
                         '>')
    if not r then return nil end
    local m, l = deliver(lane, r[1][2][1][1], r[1][2][1][2])
    if m then return m, l end
  end
  return nil
end

local now = fmt(now_ms())
for _, lane in ipairs({'p', 'b'}) do
  local delayed = lane_delayed(prefix, lane)
  local due = redis.call('ZRANGEBYSCORE', delayed, '-inf', now, 'LIMIT', 0, 100)
  for _, mid in ipairs(due) do
    redis.call('ZREM', delayed, mid)
    if redis.call('EXISTS', msg_key(prefix, mid)) == 1 then
      add_entry(prefix, mid, message_lane(prefix, mid))
    end
  end
end

local streak = tonumber(redis.call('GET', streak_key) or '0')
local order = {'p', 'b'}
if streak >= burst then order = {'b', 'p'} end
for _, lane in ipairs(order) do
  local m, l = take(lane)
  if m then
    if l == 'p' then streak = math.min(streak + 1, burst) else streak = 0 end
    redis.call('SET', streak_key, streak)
    return m
  end
end

local function last_id(lane)
  local e = redis.call('XREVRANGE', lane_stream(prefix, lane), '+', '-', 'COUNT', 1)
  if #e == 0 then return '0-0' end
  return e[1][1]
end
return {last_id('p'), last_id('b')}
)lua";

// ARGV: prefix, group, entry, mid, entry lane.
// Any delivery may acknowledge: the work is done and its result stored. Removes the message
// wherever it is (its current entry, a delayed set). NOT_FOUND when it was already gone.
inline constexpr const char* kAck = R"lua(
local prefix, group, entry, mid, entry_lane = ARGV[1], ARGV[2], ARGV[3], ARGV[4], ARGV[5]
local key = msg_key(prefix, mid)
local stream = lane_stream(prefix, entry_lane)
local current = redis.call('HMGET', key, 'entry', 'entry_lane')
local acked = redis.call('XACK', stream, group, entry)
redis.call('XDEL', stream, entry)
local current_lane = current[2] or 'b'
if current[1] and current[1] ~= '' and (current[1] ~= entry or current_lane ~= entry_lane) then
  local current_stream = lane_stream(prefix, current_lane)
  redis.call('XACK', current_stream, group, current[1])
  redis.call('XDEL', current_stream, current[1])
end
redis.call('ZREM', lane_delayed(prefix, 'p'), mid)
redis.call('ZREM', lane_delayed(prefix, 'b'), mid)
if redis.call('DEL', key) == 0 and acked == 0 then
  return redis.error_reply('NOT_FOUND message ' .. mid .. ' is not in the queue')
end
return 'OK'
)lua";

// ARGV: prefix, group, entry, mid, deliveries, delay_ms, entry lane.
// Hands the current delivery back: deliverable again (a new entry in its lane's stream) now or
// after delay (its lane's delayed set).
inline constexpr const char* kRelease = R"lua(
local prefix, group, entry, mid, entry_lane = ARGV[1], ARGV[2], ARGV[3], ARGV[4], ARGV[7]
if not current_holder(group, prefix, entry, entry_lane, mid, ARGV[5]) then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
local stream = lane_stream(prefix, entry_lane)
redis.call('XACK', stream, group, entry)
redis.call('XDEL', stream, entry)
local key = msg_key(prefix, mid)
local lane = message_lane(prefix, mid)
local delay = tonumber(ARGV[6])
if delay > 0 then
  redis.call('HSET', key, 'entry', '', 'lane', lane)
  redis.call('ZADD', lane_delayed(prefix, lane), fmt(now_ms() + delay), mid)
else
  add_entry(prefix, mid, lane)
end
return 'OK'
)lua";

// KEYS: dead. ARGV: prefix, group, entry, mid, deliveries, delivery_id, reason_code,
// reason_message, max_dead_letters, entry lane.
// Moves the current delivery's message to the dead-letter stream (capped at max_dead_letters).
inline constexpr const char* kDeadLetter = R"lua(
local dead = KEYS[1]
local prefix, group, entry, mid, entry_lane = ARGV[1], ARGV[2], ARGV[3], ARGV[4], ARGV[10]
if not current_holder(group, prefix, entry, entry_lane, mid, ARGV[5]) then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
local stream = lane_stream(prefix, entry_lane)
local key = msg_key(prefix, mid)
local m = redis.call('HMGET', key, 'job_id', 'payload', 'enqueue_ms')
redis.call('XACK', stream, group, entry)
redis.call('XDEL', stream, entry)
redis.call('DEL', key)
redis.call('XADD', dead, 'MAXLEN', ARGV[9], '*', 'job_id', m[1] or '', 'payload', m[2] or '',
           'enqueue_ms', m[3] or '0', 'delivery_id', ARGV[6], 'delivery_count', ARGV[5],
           'reason_code', ARGV[7], 'reason_message', ARGV[8], 'time_ms', fmt(now_ms()))
return 'OK'
)lua";

// ARGV: prefix, group, entry, mid, deliveries, entry lane.
// Restarts the visibility timeout of the current delivery: XCLAIM to its own holder resets the
// idle time; JUSTID leaves the delivery count alone.
inline constexpr const char* kTouch = R"lua(
local prefix, group, entry, mid, entry_lane = ARGV[1], ARGV[2], ARGV[3], ARGV[4], ARGV[6]
local holder = current_holder(group, prefix, entry, entry_lane, mid, ARGV[5])
if not holder then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
redis.call('XCLAIM', lane_stream(prefix, entry_lane), group, holder, 0, entry, 'JUSTID')
return 'OK'
)lua";

// KEYS: priority stream, priority delayed, bulk stream, bulk delayed, dead. ARGV: group.
// Returns {ready, delayed, in_flight, dead}, both lanes together.
inline constexpr const char* kStats = R"lua(
local ready, delayed, pending = 0, 0, 0
for i = 1, 3, 2 do
  local length = redis.call('XLEN', KEYS[i])
  local in_flight = redis.call('XPENDING', KEYS[i], ARGV[1])[1]
  ready = ready + length - in_flight
  pending = pending + in_flight
  delayed = delayed + redis.call('ZCARD', KEYS[i + 1])
end
return {ready, delayed, pending, redis.call('XLEN', KEYS[5])}
)lua";

}  // namespace sgalign::redis::lua
