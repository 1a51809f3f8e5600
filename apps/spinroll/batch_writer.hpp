// Rows handed to a thread of their own in batches, for output that takes as long as making
// the rows (formatting numbers, writing the file): the producer goes on while the previous
// batch is formatted. The batches are written in order, by one function, on that thread.
#pragma once

#include <cstddef>
#include <functional>
#include <thread>
#include <utility>
#include <vector>

#include "spinroll/io/batch_queue.hpp"

namespace spinroll::cli {

template <typename Row>
class BatchWriter {
 public:
  using Write = std::function<void(const std::vector<Row>&)>;

  /// `write` is called on the writer thread with each batch, in order; `end` once after
  /// the last (both may be empty).
  explicit BatchWriter(Write write, std::function<void()> end = {})
      : write_(std::move(write)), end_(std::move(end)) {
    batch_.reserve(kBatch);
    thread_ = std::thread([this] { loop(); });
  }
  ~BatchWriter() { finish(); }
  BatchWriter(const BatchWriter&) = delete;
  BatchWriter& operator=(const BatchWriter&) = delete;

  void push(const Row& row) {
    batch_.push_back(row);
    if (batch_.size() == kBatch) hand_over();
  }
  /// Writes what is left and stops the writer thread (after `end`).
  void finish() {
    if (!thread_.joinable()) return;
    hand_over();
    queue_.close();
    thread_.join();
  }

 private:
  // A batch is a few hundred kilobytes: big enough that handing it over (waking the
  // writer) is rare, small enough to stay in the cache between the two threads.
  static constexpr std::size_t kBatch = 2048;
  static constexpr std::size_t kQueued = 8;

  void hand_over() {
    if (batch_.empty()) return;
    (void)queue_.push(std::move(batch_));
    batch_ = queue_.take_spare();
    batch_.clear();
    batch_.reserve(kBatch);
  }
  void loop() {
    while (auto b = queue_.pop()) {
      if (write_) write_(*b);
      queue_.give_back(std::move(*b));
    }
    if (end_) end_();
  }

  Write write_;
  std::function<void()> end_;
  std::vector<Row> batch_;
  io::BatchQueue<std::vector<Row>> queue_{kQueued};
  std::thread thread_;
};

}  // namespace spinroll::cli
