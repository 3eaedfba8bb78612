// The Lua scripts of RedisJobQueue (redis_job_queue.cpp). Each runs atomically on the Redis
// server; docs/redis-backend.md explains the data layout they share (redis_keys.h).
//
// A delivery is named by (stream entry id, message id, delivery number); a script that acts on
// a delivery (release, dead-letter, touch) first checks that it is still the current one: the
// message's hash points at that entry, its delivery counter has not moved on, and the entry is
// still in the group's pending list. A stale delivery gets NOT_FOUND and changes nothing.
#pragma once

namespace sgalign::redis::lua {

// Helpers prepended to every queue script.
inline constexpr const char* kQueuePrelude = R"lua(
local function now_ms()
  local t = redis.call('TIME')
  return tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000)
end
local function fmt(n) return string.format('%.0f', n) end
local function msg_key(prefix, mid) return prefix .. 'queue:msg:' .. mid end
-- The consumer holding (entry, deliveries) of message mid, or nil when that delivery is stale.
local function current_holder(stream, group, prefix, entry, mid, deliveries)
  local m = redis.call('HMGET', msg_key(prefix, mid), 'entry', 'deliveries')
  if not m[1] or m[1] ~= entry or m[2] ~= deliveries then return nil end
  local p = redis.call('XPENDING', stream, group, entry, entry, 1)
  if #p == 0 then return nil end
  return p[1][2]
end
)lua";

// KEYS: stream, delayed. ARGV: prefix, mid, job_id, payload, delay_ms, exempt (0/1), max_depth.
// The depth check and the add are one step, so concurrent front ends never overshoot max_depth.
// A repeated call with the same mid (a resend after a lost reply) adds nothing.
inline constexpr const char* kEnqueue = R"lua(
local stream, delayed = KEYS[1], KEYS[2]
local prefix, mid = ARGV[1], ARGV[2]
local key = msg_key(prefix, mid)
if redis.call('EXISTS', key) == 1 then return 'OK' end
if ARGV[6] ~= '1' then
  local depth = redis.call('XLEN', stream) + redis.call('ZCARD', delayed)
  if depth >= tonumber(ARGV[7]) then return redis.error_reply('QUEUE_FULL ' .. depth) end
end
local now = now_ms()
redis.call('HSET', key, 'job_id', ARGV[3], 'payload', ARGV[4], 'enqueue_ms', fmt(now),
           'deliveries', '0', 'entry', '')
local delay = tonumber(ARGV[5])
if delay > 0 then
  redis.call('ZADD', delayed, fmt(now + delay), mid)
else
  redis.call('HSET', key, 'entry', redis.call('XADD', stream, '*', 'mid', mid))
end
return 'OK'
)lua";

// KEYS: stream, delayed, claim_cursor. ARGV: prefix, group, consumer, visibility_ms, read_entry.
// With read_entry = '': moves due delayed messages into the stream, then takes (in this order) a
// message whose delivery outlived the visibility timeout (XAUTOCLAIM, resuming the scan of the
// pending list where the last call stopped) or a new one (XREADGROUP). With read_entry = an
// entry id this consumer just read with a blocking XREADGROUP: delivers that entry.
// Returns false or {entry id, mid, delivery number, job_id, payload, enqueue_ms}.
inline constexpr const char* kDequeue = R"lua(
local stream, delayed, cursor_key = KEYS[1], KEYS[2], KEYS[3]
local prefix, group, consumer, visibility = ARGV[1], ARGV[2], ARGV[3], ARGV[4]

local function deliver(id, fields)
  local mid = nil
  fields = fields or {}
  for i = 1, #fields, 2 do if fields[i] == 'mid' then mid = fields[i + 1] end end
  if not mid or redis.call('EXISTS', msg_key(prefix, mid)) == 0 then
    -- An entry whose message was acknowledged through another delivery: drop it.
    redis.call('XACK', stream, group, id)
    redis.call('XDEL', stream, id)
    return nil
  end
  local key = msg_key(prefix, mid)
  local n = redis.call('HINCRBY', key, 'deliveries', 1)
  redis.call('HSET', key, 'entry', id)
  local m = redis.call('HMGET', key, 'job_id', 'payload', 'enqueue_ms')
  return {id, mid, fmt(n), m[1] or '', m[2] or '', m[3] or '0'}
end

if ARGV[5] ~= '' then
  local e = redis.call('XRANGE', stream, ARGV[5], ARGV[5])
  if #e == 0 then return false end
  return deliver(e[1][1], e[1][2]) or false
end

local due = redis.call('ZRANGEBYSCORE', delayed, '-inf', fmt(now_ms()), 'LIMIT', 0, 100)
for _, mid in ipairs(due) do
  redis.call('ZREM', delayed, mid)
  local key = msg_key(prefix, mid)
  if redis.call('EXISTS', key) == 1 then
    redis.call('HSET', key, 'entry', redis.call('XADD', stream, '*', 'mid', mid))
  end
end

for _ = 1, 4 do
  local cursor = redis.call('GET', cursor_key) or '0-0'
  local claimed = redis.call('XAUTOCLAIM', stream, group, consumer, visibility, cursor,
                             'COUNT', 1)
  redis.call('SET', cursor_key, claimed[1])
  for _, e in ipairs(claimed[2]) do
    local m = deliver(e[1], e[2])
    if m then return m end
  end
  if claimed[1] == '0-0' then break end
end

for _ = 1, 4 do
  local r = redis.call('XREADGROUP', 'GROUP', group, consumer, 'COUNT', 1, 'STREAMS', stream,
                       '>')
  if not r then return false end
  local m = deliver(r[1][2][1][1], r[1][2][1][2])
  if m then return m end
end
return false
)lua";

// KEYS: stream, delayed. ARGV: prefix, group, entry, mid.
// Any delivery may acknowledge: the work is done and its result stored. Removes the message
// wherever it is (its current entry, the delayed set). NOT_FOUND when it was already gone.
inline constexpr const char* kAck = R"lua(
local stream, delayed = KEYS[1], KEYS[2]
local prefix, group, entry, mid = ARGV[1], ARGV[2], ARGV[3], ARGV[4]
local key = msg_key(prefix, mid)
local current = redis.call('HGET', key, 'entry')
local acked = redis.call('XACK', stream, group, entry)
redis.call('XDEL', stream, entry)
if current and current ~= '' and current ~= entry then
  redis.call('XACK', stream, group, current)
  redis.call('XDEL', stream, current)
end
redis.call('ZREM', delayed, mid)
if redis.call('DEL', key) == 0 and acked == 0 then
  return redis.error_reply('NOT_FOUND message ' .. mid .. ' is not in the queue')
end
return 'OK'
)lua";

// KEYS: stream, delayed. ARGV: prefix, group, entry, mid, deliveries, delay_ms.
// Hands the current delivery back: deliverable again (a new stream entry) now or after delay.
inline constexpr const char* kRelease = R"lua(
local stream, delayed = KEYS[1], KEYS[2]
local prefix, group, entry, mid = ARGV[1], ARGV[2], ARGV[3], ARGV[4]
if not current_holder(stream, group, prefix, entry, mid, ARGV[5]) then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
redis.call('XACK', stream, group, entry)
redis.call('XDEL', stream, entry)
local key = msg_key(prefix, mid)
local delay = tonumber(ARGV[6])
if delay > 0 then
  redis.call('HSET', key, 'entry', '')
  redis.call('ZADD', delayed, fmt(now_ms() + delay), mid)
else
  redis.call('HSET', key, 'entry', redis.call('XADD', stream, '*', 'mid', mid))
end
return 'OK'
)lua";

// KEYS: stream, dead. ARGV: prefix, group, entry, mid, deliveries, delivery_id, reason_code,
// reason_message, max_dead_letters.
// Moves the current delivery's message to the dead-letter stream (capped at max_dead_letters).
inline constexpr const char* kDeadLetter = R"lua(
local stream, dead = KEYS[1], KEYS[2]
local prefix, group, entry, mid = ARGV[1], ARGV[2], ARGV[3], ARGV[4]
if not current_holder(stream, group, prefix, entry, mid, ARGV[5]) then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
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

// KEYS: stream. ARGV: prefix, group, entry, mid, deliveries.
// Restarts the visibility timeout of the current delivery: XCLAIM to its own holder resets the
// idle time; JUSTID leaves the delivery count alone.
inline constexpr const char* kTouch = R"lua(
local stream = KEYS[1]
local prefix, group, entry, mid = ARGV[1], ARGV[2], ARGV[3], ARGV[4]
local holder = current_holder(stream, group, prefix, entry, mid, ARGV[5])
if not holder then
  return redis.error_reply('NOT_FOUND delivery ' .. entry .. ' is no longer current')
end
redis.call('XCLAIM', stream, group, holder, 0, entry, 'JUSTID')
return 'OK'
)lua";

// KEYS: stream, delayed, dead. ARGV: group. Returns {ready, delayed, in_flight, dead}.
inline constexpr const char* kStats = R"lua(
local length = redis.call('XLEN', KEYS[1])
local pending = redis.call('XPENDING', KEYS[1], ARGV[1])[1]
return {length - pending, redis.call('ZCARD', KEYS[2]), pending, redis.call('XLEN', KEYS[3])}
)lua";

}  // namespace sgalign::redis::lua
