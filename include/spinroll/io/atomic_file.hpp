// An output file that appears only when it is complete: data go to a temporary file
// beside the target, which commit() renames into place. Without commit() (an error,
// an exception) the temporary file is removed and an existing target is left as it was.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "spinroll/io/error.hpp"

namespace spinroll::io {

class AtomicFile {
 public:
  AtomicFile() = default;
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  [[nodiscard]] std::optional<Error> open(const std::string& path);
  /// Buffered write; errors are reported by flush() or commit().
  void write(std::string_view data);
  /// The write buffer itself, to format into without a copy; call written() after.
  [[nodiscard]] std::string& buffer() noexcept { return buffer_; }
  /// Writes the buffer out when it is full.
  void written() {
    if (buffer_.size() >= kBufferSize) (void)flush_buffer();
  }
  [[nodiscard]] std::optional<Error> commit();
  /// Removes the temporary file; the target is untouched.
  void discard() noexcept;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The temporary file beside the target while open (empty after commit or discard).
  [[nodiscard]] const std::string& temp_path() const noexcept { return temp_path_; }

 private:
  [[nodiscard]] bool flush_buffer();
  void write_all(std::string_view data);

  static constexpr std::size_t kBufferSize = std::size_t{1} << 20;

  std::string path_;
  std::string temp_path_;
  int fd_{-1};
  std::string buffer_;
  int write_errno_{0};
};

}  // namespace spinroll::io
