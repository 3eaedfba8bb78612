// The REST gateway's connection queue: httplib hands every accepted connection to a TaskQueue;
// this one runs them on a fixed pool of threads and marks the connections that had to wait
// behind more than `max_queued` others as overloaded, so that the gateway answers them at once
// with a JSON 503 (UNAVAILABLE) instead of serving them late or closing them unanswered.
//
// Thread-safety: Enqueue() and Shutdown() may be called from any thread (httplib calls them from
// its accept thread). ConnectionIsOverloaded() reads the mark of the connection being served on
// the calling thread; it is false on any thread that is not one of the pool's.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {

class RestConnectionQueue final : public httplib::TaskQueue {
 public:
  RestConnectionQueue(std::size_t threads, std::size_t max_queued);
  ~RestConnectionQueue() override;  // Shutdown()s
  RestConnectionQueue(const RestConnectionQueue&) = delete;
  RestConnectionQueue& operator=(const RestConnectionQueue&) = delete;

  void enqueue(std::function<void()> serve_connection) override;
  // Serves what is queued, then joins the threads. Idempotent.
  void shutdown() override;

  static bool ConnectionIsOverloaded();

 private:
  struct Connection {
    std::function<void()> serve;
    bool overloaded = false;
  };
  void Run();

  const std::size_t max_queued_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Connection> queue_;  // guarded by mutex_
  bool stopping_ = false;         // guarded by mutex_
  std::vector<std::thread> threads_;
};

}  // namespace sgalign::service
