// A bounded queue of batches between two threads (a reader ahead of the estimator, a
// writer behind it): the producer fills a batch and pushes it, the consumer pops it, works
// through it and gives it back, so batches are reused (their memory allocated and warm)
// and at most `capacity` wait. Handing over a batch of a thousand rows makes the locking
// rare; the order of the batches is kept.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace spinroll::io {

template <typename Batch>
class BatchQueue {
 public:
  explicit BatchQueue(std::size_t capacity) : capacity_(capacity > 0 ? capacity : 1) {}

  /// A batch given back earlier (its contents as left), or a new one.
  [[nodiscard]] Batch take_spare() {
    std::lock_guard lock(mutex_);
    if (spare_.empty()) return Batch{};
    Batch b = std::move(spare_.back());
    spare_.pop_back();
    return b;
  }
  /// Waits for room and queues the batch; false (the batch dropped) once cancel()ed.
  bool push(Batch&& batch) {
    {
      std::unique_lock lock(mutex_);
      room_.wait(lock, [this] { return cancelled_ || full_.size() < capacity_; });
      if (cancelled_) return false;
      full_.push_back(std::move(batch));
    }
    filled_.notify_one();
    return true;
  }
  /// The producer is done: pop() returns nothing once the queue is empty.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    filled_.notify_all();
  }
  /// The consumer is done: push() returns false from now on (a waiting producer wakes).
  void cancel() {
    {
      std::lock_guard lock(mutex_);
      cancelled_ = true;
    }
    room_.notify_all();
  }
  /// Waits for the next batch; nothing once the queue is closed and empty.
  [[nodiscard]] std::optional<Batch> pop() {
    std::optional<Batch> b;
    {
      std::unique_lock lock(mutex_);
      filled_.wait(lock, [this] { return closed_ || !full_.empty(); });
      if (full_.empty()) return b;
      b.emplace(std::move(full_.front()));
      full_.pop_front();
    }
    room_.notify_one();
    return b;
  }
  /// A batch the consumer is done with, to be taken again by take_spare().
  void give_back(Batch&& batch) {
    std::lock_guard lock(mutex_);
    spare_.push_back(std::move(batch));
  }
  /// Empties the queue and opens it again (after both threads stopped using it).
  void reset() {
    std::lock_guard lock(mutex_);
    for (auto& b : full_) spare_.push_back(std::move(b));
    full_.clear();
    closed_ = cancelled_ = false;
  }

 private:
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable filled_, room_;
  std::deque<Batch> full_;
  std::vector<Batch> spare_;
  bool closed_{false};
  bool cancelled_{false};
};

}  // namespace spinroll::io
