#include "spinroll/estimation/read_ahead_source.hpp"

#include <utility>

namespace spinroll {

ReadAheadSource::ReadAheadSource(RowSource& inner, std::size_t batch_rows, std::size_t batches)
    : inner_(inner),
      batch_rows_(batch_rows > 0 ? batch_rows : 1),
      max_batches_(batches > 0 ? batches : 1) {
  start();
}

ReadAheadSource::~ReadAheadSource() {
  stop();
}

void ReadAheadSource::start() {
  stopping_ = false;
  full_.clear();
  current_ = Batch{};
  next_row_ = 0;
  bytes_ = 0;
  reader_ = std::thread([this] { read_loop(); });
}

void ReadAheadSource::stop() {
  if (!reader_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  emptied_.notify_one();
  reader_.join();
}

void ReadAheadSource::read_loop() {
  for (;;) {
    Batch b;
    {
      std::lock_guard lock(mutex_);
      if (!spare_.empty()) {
        b = std::move(spare_.back());
        spare_.pop_back();
      }
    }
    b.rows.resize(batch_rows_);
    b.end = io::ReadStatus::row;
    std::size_t n = 0;
    while (n < batch_rows_) {
      const io::ReadStatus s = inner_.next(b.rows[n]);
      if (s != io::ReadStatus::row) {
        b.end = s;
        break;
      }
      ++n;
    }
    b.rows.resize(n);
    b.bytes = inner_.bytes_read();
    const bool last = b.end != io::ReadStatus::row;
    {
      std::unique_lock lock(mutex_);
      if (b.end == io::ReadStatus::error) inner_error_ = inner_.error();
      emptied_.wait(lock, [this] { return stopping_ || full_.size() < max_batches_; });
      if (stopping_) return;
      full_.push_back(std::move(b));
    }
    filled_.notify_one();
    if (last) return;
  }
}

io::ReadStatus ReadAheadSource::next(io::LogRow& row) {
  while (next_row_ == current_.rows.size()) {
    if (current_.end != io::ReadStatus::row) {
      // The end or the error stays what every later call returns.
      return current_.end;
    }
    {
      std::unique_lock lock(mutex_);
      filled_.wait(lock, [this] { return !full_.empty(); });
      if (current_.rows.capacity() > 0) spare_.push_back(std::move(current_));
      current_ = std::move(full_.front());
      full_.pop_front();
      if (current_.end == io::ReadStatus::error) error_ = inner_error_;
    }
    emptied_.notify_one();
    next_row_ = 0;
    bytes_ = current_.bytes;
  }
  row = current_.rows[next_row_++];
  return io::ReadStatus::row;
}

bool ReadAheadSource::rewind() {
  stop();
  const bool ok = inner_.rewind();
  error_ = {};
  inner_error_ = {};
  if (ok) {
    start();
  } else {
    // Nothing more to read: the end, as the inner source left it.
    current_ = Batch{};
    current_.end = io::ReadStatus::end;
    next_row_ = 0;
  }
  return ok;
}

}  // namespace spinroll
