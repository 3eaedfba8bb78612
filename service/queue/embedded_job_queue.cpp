#include "service/queue/embedded_job_queue.h"

#include <algorithm>
#include <array>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <unordered_map>

#include <fmt/format.h>

namespace sgalign::service {
namespace {

using SteadyTime = std::chrono::steady_clock::time_point;

// One message and where it is in its life. Guarded by EmbeddedJobQueue::mu_.
struct Entry {
  std::string job_id;
  std::string payload;
  WallTime enqueue_time{};
  std::int32_t deliveries = 0;  // deliveries so far
  QueueLane lane = QueueLane::kBulk;
  bool in_flight = false;
  SteadyTime visible_at{};  // delayed: becomes ready; in flight: visibility expires
  bool timed = false;       // waiting in timed_ (delayed or in flight)
};

std::string DeliveryId(std::uint64_t seq, std::int32_t delivery) {
  return fmt::format("{}-{}", seq, delivery);
}

// Parses "<seq>-<delivery>"; false if malformed.
bool ParseDeliveryId(const std::string& id, std::uint64_t* seq, std::int32_t* delivery) {
  const auto dash = id.find('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 >= id.size()) return false;
  try {
    *seq = std::stoull(id.substr(0, dash));
    *delivery = std::stoi(id.substr(dash + 1));
  } catch (...) {
    return false;
  }
  return true;
}

class EmbeddedJobQueue final : public JobQueue {
 public:
  explicit EmbeddedJobQueue(const EmbeddedQueueOptions& options) : options_(options) {
    if (!options_.now) options_.now = [] { return std::chrono::steady_clock::now(); };
  }

  Status Enqueue(const std::string& job_id, std::string payload,
                 const EnqueueOptions& options) override {
    std::lock_guard lock(mu_);
    if (shut_down_) return {StatusCode::kUnavailable, "the job queue is shut down"};
    const auto lane = static_cast<std::size_t>(options.lane);
    const std::int64_t limit = options.lane == QueueLane::kPriority
                                   ? options_.max_priority_depth.value_or(options_.max_depth)
                                   : options_.max_depth;
    if (!options.exempt_from_limit && depth_of_lane_[lane] >= limit) {
      return ResourceExhausted(
          "the job queue is full ({} {} tasks waiting or running); retry later",
          depth_of_lane_[lane], options.lane == QueueLane::kPriority ? "small-job" : "bulk");
    }
    const std::uint64_t seq = next_seq_++;
    Entry& e = entries_[seq];
    ++tasks_of_job_[job_id];
    ++depth_of_lane_[lane];
    e.lane = options.lane;
    e.job_id = job_id;
    e.payload = std::move(payload);
    e.enqueue_time = WallClock::now();
    if (options.delay.count() > 0) {
      Schedule(seq, e, options_.now() + options.delay);
    } else {
      ReadyOf(e).push_back(seq);
    }
    cv_.notify_one();
    return Status::Ok();
  }

  StatusOr<std::optional<QueueMessage>> Dequeue(const std::string& consumer,
                                                std::chrono::milliseconds wait) override {
    (void)consumer;
    std::unique_lock lock(mu_);
    const auto give_up = std::chrono::steady_clock::now() + wait;
    for (;;) {
      if (shut_down_) return std::optional<QueueMessage>{};
      PromoteDue();
      std::uint64_t seq = 0;
      while (PopReady(&seq)) {
        auto it = entries_.find(seq);
        if (it == entries_.end() || it->second.in_flight || it->second.timed) continue;
        Entry& e = it->second;
        priority_streak_ =
            e.lane == QueueLane::kPriority ? std::min(priority_streak_ + 1, kPriorityBurst) : 0;
        e.in_flight = true;
        ++e.deliveries;
        Schedule(seq, e, options_.now() + options_.visibility_timeout);
        QueueMessage m;
        m.delivery_id = DeliveryId(seq, e.deliveries);
        m.job_id = e.job_id;
        m.payload = e.payload;
        m.delivery_count = e.deliveries;
        m.enqueue_time = e.enqueue_time;
        return std::optional<QueueMessage>(std::move(m));
      }
      const auto real_now = std::chrono::steady_clock::now();
      if (real_now >= give_up) return std::optional<QueueMessage>{};
      // Wake at least every 50 ms while timed entries exist: they may become due (the time
      // source may be injected, so it cannot be waited on directly).
      auto until = give_up;
      if (!timed_.empty()) until = std::min(until, real_now + std::chrono::milliseconds(50));
      cv_.wait_until(lock, until);
    }
  }

  Status Ack(const QueueMessage& message) override {
    std::lock_guard lock(mu_);
    std::uint64_t seq = 0;
    std::int32_t delivery = 0;
    if (!ParseDeliveryId(message.delivery_id, &seq, &delivery)) {
      return InvalidArgument("malformed delivery id '{}'", message.delivery_id);
    }
    // Any delivery may ack: the work is done and its result stored.
    auto it = entries_.find(seq);
    if (it == entries_.end()) return NotFound("message {} is not in the queue", seq);
    Erase(it);
    return Status::Ok();
  }

  Status Release(const QueueMessage& message, std::chrono::milliseconds delay) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(auto found, FindCurrent(message));
    auto& [seq, e] = found;
    e->in_flight = false;
    if (delay.count() > 0) {
      Schedule(seq, *e, options_.now() + delay);
    } else {
      e->timed = false;
      ReadyOf(*e).push_back(seq);
    }
    cv_.notify_one();
    return Status::Ok();
  }

  Status DeadLetter(const QueueMessage& message, const Status& reason) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(auto found, FindCurrent(message));
    auto& [seq, e] = found;
    sgalign::service::DeadLetter letter;
    letter.message = message;
    letter.reason = reason;
    letter.time = WallClock::now();
    dead_.push_back(std::move(letter));
    while (static_cast<std::int64_t>(dead_.size()) > options_.max_dead_letters) dead_.pop_front();
    ++dead_total_;
    Erase(entries_.find(seq));
    return Status::Ok();
  }

  Status Touch(const QueueMessage& message) override {
    std::lock_guard lock(mu_);
    SGALIGN_ASSIGN_OR_RETURN(auto found, FindCurrent(message));
    auto& [seq, e] = found;
    Schedule(seq, *e, options_.now() + options_.visibility_timeout);
    return Status::Ok();
  }

  StatusOr<QueueStats> Stats() override {
    std::lock_guard lock(mu_);
    PromoteDue();
    QueueStats s;
    for (const auto& [seq, e] : entries_) {
      if (e.in_flight) {
        ++s.in_flight;
      } else if (e.timed) {
        ++s.delayed;
      } else {
        ++s.ready;
      }
    }
    s.dead_lettered = static_cast<std::int64_t>(dead_.size());
    return s;
  }

  StatusOr<bool> HoldsTaskOf(const std::string& job_id) override {
    std::lock_guard lock(mu_);
    return tasks_of_job_.contains(job_id);
  }

  StatusOr<std::vector<sgalign::service::DeadLetter>> ListDeadLetters(int limit) override {
    std::lock_guard lock(mu_);
    std::vector<sgalign::service::DeadLetter> out;
    for (auto it = dead_.rbegin(); it != dead_.rend() && static_cast<int>(out.size()) < limit;
         ++it) {
      out.push_back(*it);
    }
    return out;
  }

  void Shutdown() override {
    std::lock_guard lock(mu_);
    shut_down_ = true;
    cv_.notify_all();
  }

 private:
  // Removes the entry and its count in tasks_of_job_.
  void Erase(std::map<std::uint64_t, Entry>::iterator it) {
    --depth_of_lane_[static_cast<std::size_t>(it->second.lane)];
    auto count = tasks_of_job_.find(it->second.job_id);
    if (count != tasks_of_job_.end() && --count->second == 0) tasks_of_job_.erase(count);
    entries_.erase(it);
  }

  // Puts the entry in the timed index (delayed, or in flight until its visibility expires).
  void Schedule(std::uint64_t seq, Entry& e, SteadyTime at) {
    e.visible_at = at;
    e.timed = true;
    timed_.emplace(at, seq);
  }

  // Moves due delayed entries and expired in-flight ones to the ready list. Stale index entries
  // (the entry was rescheduled, acked or released) are skipped.
  void PromoteDue() {
    const SteadyTime now = options_.now();
    while (!timed_.empty() && timed_.begin()->first <= now) {
      const auto [at, seq] = *timed_.begin();
      timed_.erase(timed_.begin());
      auto it = entries_.find(seq);
      if (it == entries_.end() || !it->second.timed || it->second.visible_at != at) continue;
      it->second.timed = false;
      it->second.in_flight = false;  // visibility expired: deliverable again
      ReadyOf(it->second).push_back(seq);
    }
  }

  std::deque<std::uint64_t>& ReadyOf(const Entry& e) {
    return ready_[static_cast<std::size_t>(e.lane)];
  }

  // The next ready sequence number: the priority lane's, unless it has had kPriorityBurst
  // deliveries in a row and a bulk one waits. Stale numbers are the caller's to skip.
  bool PopReady(std::uint64_t* seq) {
    auto& priority = ready_[static_cast<std::size_t>(QueueLane::kPriority)];
    auto& bulk = ready_[static_cast<std::size_t>(QueueLane::kBulk)];
    const bool bulk_turn = !bulk.empty() && priority_streak_ >= kPriorityBurst;
    auto& from = priority.empty() || bulk_turn ? bulk : priority;
    if (from.empty()) return false;
    *seq = from.front();
    from.pop_front();
    return true;
  }

  // The entry of a message whose delivery is still the current one.
  StatusOr<std::pair<std::uint64_t, Entry*>> FindCurrent(const QueueMessage& message) {
    std::uint64_t seq = 0;
    std::int32_t delivery = 0;
    if (!ParseDeliveryId(message.delivery_id, &seq, &delivery)) {
      return InvalidArgument("malformed delivery id '{}'", message.delivery_id);
    }
    auto it = entries_.find(seq);
    if (it == entries_.end() || !it->second.in_flight || it->second.deliveries != delivery) {
      return NotFound("delivery {} is no longer current", message.delivery_id);
    }
    return std::pair<std::uint64_t, Entry*>(seq, &it->second);
  }

  EmbeddedQueueOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::uint64_t, Entry> entries_;             // guarded by mu_
  std::unordered_map<std::string, int> tasks_of_job_;  // entries per job id; guarded by mu_
  std::array<std::deque<std::uint64_t>, 2> ready_;     // per QueueLane; guarded by mu_
  std::array<std::int64_t, 2> depth_of_lane_{};        // entries per QueueLane; guarded by mu_
  int priority_streak_ = 0;  // priority deliveries since the last bulk one; guarded by mu_
  std::multimap<SteadyTime, std::uint64_t> timed_;  // guarded by mu_
  std::deque<sgalign::service::DeadLetter> dead_;   // guarded by mu_
  std::int64_t dead_total_ = 0;                     // guarded by mu_
  std::uint64_t next_seq_ = 1;                      // guarded by mu_
  bool shut_down_ = false;                          // guarded by mu_
};

}  // namespace

std::unique_ptr<JobQueue> NewEmbeddedJobQueue(const EmbeddedQueueOptions& options) {
  return std::make_unique<EmbeddedJobQueue>(options);
}

}  // namespace sgalign::service
