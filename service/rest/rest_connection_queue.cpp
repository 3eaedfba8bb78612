#include "service/rest/rest_connection_queue.h"

namespace sgalign::service {
namespace {

thread_local bool serving_overloaded_connection = false;

}  // namespace

RestConnectionQueue::RestConnectionQueue(std::size_t threads, std::size_t max_queued)
    : max_queued_(max_queued) {
  threads_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { Run(); });
}

RestConnectionQueue::~RestConnectionQueue() { shutdown(); }

void RestConnectionQueue::enqueue(std::function<void()> serve_connection) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back({std::move(serve_connection), queue_.size() >= max_queued_});
  }
  ready_.notify_one();
}

void RestConnectionQueue::shutdown() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
}

bool RestConnectionQueue::ConnectionIsOverloaded() { return serving_overloaded_connection; }

void RestConnectionQueue::Run() {
  for (;;) {
    Connection connection;
    {
      std::unique_lock lock(mutex_);
      ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left to serve
      connection = std::move(queue_.front());
      queue_.pop_front();
    }
    serving_overloaded_connection = connection.overloaded;
    connection.serve();  // httplib's connection handler catches what its handlers throw
    serving_overloaded_connection = false;
  }
}

}  // namespace sgalign::service
