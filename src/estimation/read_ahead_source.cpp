#include "spinroll/estimation/read_ahead_source.hpp"

#include <utility>

namespace spinroll {

ReadAheadSource::ReadAheadSource(RowSource& inner, std::size_t batch_rows, std::size_t batches)
    : inner_(inner), batch_rows_(batch_rows > 0 ? batch_rows : 1), queue_(batches) {
  start();
}

ReadAheadSource::~ReadAheadSource() {
  stop();
}

void ReadAheadSource::start() {
  queue_.reset();
  current_ = Batch{};
  next_row_ = 0;
  bytes_ = 0;
  reader_ = std::thread([this] { read_loop(); });
}

void ReadAheadSource::stop() {
  if (!reader_.joinable()) return;
  queue_.cancel();
  reader_.join();
}

void ReadAheadSource::read_loop() {
  for (;;) {
    Batch b = queue_.take_spare();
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
    // Set before the batch is queued: the queue's lock orders it before the consumer's read.
    if (b.end == io::ReadStatus::error) inner_error_ = inner_.error();
    if (!queue_.push(std::move(b)) || last) return;
  }
}

io::ReadStatus ReadAheadSource::next(io::LogRow& row) {
  while (next_row_ == current_.rows.size()) {
    // The end or the error stays what every later call returns.
    if (current_.end != io::ReadStatus::row) return current_.end;
    std::optional<Batch> b = queue_.pop();
    if (!b) return io::ReadStatus::end;  // not reached: the last batch says how it ended
    if (current_.rows.capacity() > 0) queue_.give_back(std::move(current_));
    current_ = std::move(*b);
    if (current_.end == io::ReadStatus::error) error_ = inner_error_;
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
