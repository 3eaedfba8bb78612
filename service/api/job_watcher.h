// JobWatcher: waits on jobs for many callers at once without a thread per waiter. One thread
// reads the jobs being watched (one Get per distinct job) and calls each watch's callback when
// the record's version grew, when the watch's time is up, or when the job cannot be read. It
// reads a job at once when the store reports a change to it (JobStore::AddChangeListener: the
// changes made in this process, e.g. by in-process workers), and every job every
// `poll_interval` (the changes made by other processes, timeouts). gRPC reactors (WaitJob, StreamJobProgress, the synchronous
// calls) and the REST handlers (through WaitBlocking) share it.
//
// Thread-safety: Watch(), Unwatch() and WaitBlocking() may be called from any thread. Callbacks
// run on the watcher thread, one at a time; they must not block, and may call Unwatch() (of any
// watch, their own included). Ownership: the store is borrowed and must outlive the watcher.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <mutex>
#include <string>
#include <thread>

#include "service/job_record.h"
#include "service/store/job_store.h"

namespace sgalign::service {

class JobWatcher {
 public:
  // Why a callback is called.
  enum class Event { kChanged, kTimedOut, kError };
  // Return true to keep watching (for kChanged only; kTimedOut and kError end the watch).
  using Callback = std::function<bool(Event, const StatusOr<JobRecord>&)>;

  JobWatcher(JobStore& store, std::chrono::milliseconds poll_interval);
  ~JobWatcher();  // Stop()s
  JobWatcher(const JobWatcher&) = delete;
  JobWatcher& operator=(const JobWatcher&) = delete;

  // Calls `callback` once the job's version exceeds `known_version` (0 = report the current
  // record at the next poll), and again on every later change while it returns true; with
  // kTimedOut when `until` passes first. Returns an id for Unwatch().
  std::uint64_t Watch(std::string job_id, std::uint64_t known_version,
                      std::chrono::steady_clock::time_point until, Callback callback);
  // After Unwatch() returns, the callback is not running and will not be called again (unless
  // Unwatch() is called from that very callback, which then finishes normally).
  void Unwatch(std::uint64_t watch_id);

  // Blocks until the job is terminal or `until` passes; returns the last record read.
  StatusOr<JobRecord> WaitBlocking(const std::string& job_id,
                                   std::chrono::steady_clock::time_point until);

  // Ends the thread; pending watches are dropped without a call. Idempotent.
  void Stop();

 private:
  struct WatchEntry {
    std::string job_id;
    std::uint64_t known_version = 0;
    std::chrono::steady_clock::time_point until;
    Callback callback;
  };
  void Run();
  void OnStoreChange(const std::string& job_id);

  JobStore& store_;
  const std::chrono::milliseconds poll_interval_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::uint64_t, WatchEntry> watches_;  // guarded by mu_
  std::uint64_t next_id_ = 1;                    // guarded by mu_
  std::uint64_t in_callback_ = 0;                // watch whose callback runs now; mu_
  std::thread::id watcher_thread_;
  bool stop_ = false;                            // guarded by mu_
  std::set<std::string> changed_;                // reported by the store since the last read; mu_
  std::uint64_t listener_id_ = 0;
  std::condition_variable callback_done_;
  std::thread thread_;
};

}  // namespace sgalign::service
