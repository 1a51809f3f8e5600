// A row source that reads ahead of its consumer on a thread of its own: the log is read
// and parsed in batches while the estimator works on the rows before them, so that on two
// cores parsing and filtering overlap. The rows, the errors and their order are the inner
// source's, exactly; memory is bounded (a few batches of rows).
#pragma once

#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/io/batch_queue.hpp"

namespace spinroll {

class ReadAheadSource final : public RowSource {
 public:
  /// Rows are handed over in batches of `batch_rows`, at most `batches` of them read
  /// ahead. The inner source is only used by the reading thread from then on (its header
  /// queries excepted, which must not change while rows are read).
  explicit ReadAheadSource(RowSource& inner, std::size_t batch_rows = 1024,
                           std::size_t batches = 4);
  ~ReadAheadSource() override;
  ReadAheadSource(const ReadAheadSource&) = delete;
  ReadAheadSource& operator=(const ReadAheadSource&) = delete;

  [[nodiscard]] io::ReadStatus next(io::LogRow& row) override;
  [[nodiscard]] io::Error error() const override { return error_; }
  [[nodiscard]] bool has_magnetometer() const override { return inner_.has_magnetometer(); }
  [[nodiscard]] bool has_channel(io::Channel c) const override { return inner_.has_channel(c); }
  /// The bytes the rows given so far were read from (not the bytes read ahead).
  [[nodiscard]] std::uint64_t bytes_read() const override { return bytes_; }
  [[nodiscard]] std::uint64_t size_bytes() const override { return inner_.size_bytes(); }
  [[nodiscard]] bool can_rewind() const override { return inner_.can_rewind(); }
  /// Stops the reading thread, rewinds the inner source and reads ahead from its start.
  [[nodiscard]] bool rewind() override;

 private:
  struct Batch {
    std::vector<io::LogRow> rows;
    /// How the batch ended: `row` when it is full and more may follow.
    io::ReadStatus end{io::ReadStatus::row};
    /// The inner source's bytes_read() after the batch's last row.
    std::uint64_t bytes{0};
  };

  void start();
  void stop();
  void read_loop();

  RowSource& inner_;
  std::size_t batch_rows_;
  io::BatchQueue<Batch> queue_;
  /// The inner source's error, set by the reading thread before it queues its last batch.
  io::Error inner_error_;

  // The consumer's.
  Batch current_;
  std::size_t next_row_{0};
  std::uint64_t bytes_{0};
  io::Error error_;
  std::thread reader_;
};

}  // namespace spinroll
