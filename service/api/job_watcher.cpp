#include "service/api/job_watcher.h"

#include <future>
#include <unordered_map>
#include <vector>

namespace sgalign::service {

JobWatcher::JobWatcher(JobStore& store, std::chrono::milliseconds poll_interval)
    : store_(store), poll_interval_(poll_interval) {
  listener_id_ = store_.AddChangeListener([this](const std::string& id) { OnStoreChange(id); });
  thread_ = std::thread([this] { Run(); });
  watcher_thread_ = thread_.get_id();
}

JobWatcher::~JobWatcher() {
  store_.RemoveChangeListener(listener_id_);
  Stop();
}

void JobWatcher::OnStoreChange(const std::string& job_id) {
  std::lock_guard lock(mu_);
  if (stop_ || watches_.empty()) return;
  changed_.insert(job_id);
  cv_.notify_all();
}

std::uint64_t JobWatcher::Watch(std::string job_id, std::uint64_t known_version,
                                std::chrono::steady_clock::time_point until, Callback callback) {
  std::lock_guard lock(mu_);
  const std::uint64_t id = next_id_++;
  changed_.insert(job_id);  // read it at once: it may have changed already
  watches_[id] = WatchEntry{std::move(job_id), known_version, until, std::move(callback)};
  cv_.notify_all();
  return id;
}

void JobWatcher::Unwatch(std::uint64_t watch_id) {
  if (watch_id == 0) return;  // no watch (0 is never an id): nothing to wait for
  std::unique_lock lock(mu_);
  watches_.erase(watch_id);
  if (std::this_thread::get_id() == watcher_thread_) return;
  callback_done_.wait(lock, [&] { return in_callback_ != watch_id; });
}

StatusOr<JobRecord> JobWatcher::WaitBlocking(const std::string& job_id,
                                             std::chrono::steady_clock::time_point until) {
  auto promise = std::make_shared<std::promise<StatusOr<JobRecord>>>();
  auto future = promise->get_future();
  Watch(job_id, 0, until, [promise](Event event, const StatusOr<JobRecord>& record) {
    if (event == Event::kChanged && record.ok() && !IsTerminal(record->state)) return true;
    promise->set_value(record);
    return false;
  });
  return future.get();
}

void JobWatcher::Stop() {
  {
    std::lock_guard lock(mu_);
    if (stop_) return;
    stop_ = true;
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mu_);
  watches_.clear();
}

void JobWatcher::Run() {
  std::unique_lock lock(mu_);
  auto next_poll = std::chrono::steady_clock::now();
  while (!stop_) {
    if (watches_.empty()) {
      changed_.clear();
      cv_.wait(lock, [this] { return stop_ || !watches_.empty(); });
      next_poll = std::chrono::steady_clock::now();
      continue;
    }
    // Every watched job when the poll is due, else only those the store reported changed; each
    // read once, outside the lock.
    const bool poll = std::chrono::steady_clock::now() >= next_poll;
    std::unordered_map<std::string, StatusOr<JobRecord>> records;
    for (const auto& [id, w] : watches_) {
      if (poll || changed_.contains(w.job_id)) {
        records.try_emplace(w.job_id, Status(StatusCode::kUnknown, ""));
      }
    }
    changed_.clear();
    if (poll) next_poll = std::chrono::steady_clock::now() + poll_interval_;
    lock.unlock();
    for (auto& [job_id, record] : records) record = store_.Get(job_id);
    lock.lock();
    const auto now = std::chrono::steady_clock::now();
    std::vector<std::uint64_t> ids;
    ids.reserve(watches_.size());
    for (const auto& [id, w] : watches_) ids.push_back(id);
    for (std::uint64_t id : ids) {
      auto it = watches_.find(id);
      if (it == watches_.end()) continue;  // unwatched by an earlier callback
      auto rec = records.find(it->second.job_id);
      if (rec == records.end()) continue;  // not read this round (added while reading)
      Event event;
      if (!rec->second.ok()) {
        event = Event::kError;
      } else if (rec->second->version > it->second.known_version) {
        event = Event::kChanged;
      } else if (now >= it->second.until) {
        event = Event::kTimedOut;
      } else {
        continue;
      }
      if (event == Event::kChanged) it->second.known_version = rec->second->version;
      Callback callback = it->second.callback;  // the entry may be erased by the callback
      in_callback_ = id;
      lock.unlock();
      const bool keep = callback(event, rec->second);
      lock.lock();
      in_callback_ = 0;
      callback_done_.notify_all();
      if (!keep || event != Event::kChanged) watches_.erase(id);
    }
    cv_.wait_until(lock, next_poll, [this] { return stop_ || !changed_.empty(); });
  }
}

}  // namespace sgalign::service
