// An output file that never replaces what is not a finished output of ours.
// - A regular file (or a name not taken yet) appears only when it is complete: data go
//   to a temporary file beside it, which commit() renames into place. Without commit()
//   (an error, an exception) the temporary file is removed and an existing file is left
//   as it was.
// - A symbolic link is followed (to its final target, which gets the same treatment):
//   the link itself stays.
// - A FIFO, a character device (/dev/null, a terminal, a serial line) or "-" (standard
//   output) is written in place: it cannot be replaced, and what was written stays written.
// Temporary files are registered (io/temporary_files.hpp) so that a signal handler can
// remove them.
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
  /// Writes out what is buffered and closes the file, so that every write error is known,
  /// without moving anything into place yet (commit() does; a second finish() does
  /// nothing). For outputs that must all be complete before any of them appears.
  [[nodiscard]] std::optional<Error> finish();
  /// finish(), then the temporary file renamed over the target.
  [[nodiscard]] std::optional<Error> commit();
  /// Removes the temporary file; the target is untouched.
  void discard() noexcept;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The temporary file beside the target while open (empty after commit or discard).
  [[nodiscard]] const std::string& temp_path() const noexcept { return temp_path_; }
  /// Written in place (FIFO, character device, standard output), not through a temporary file.
  [[nodiscard]] bool in_place() const noexcept { return temp_path_.empty() && fd_ >= 0; }
  /// The descriptor written to (the temporary file's, or the target's when in place).
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  [[nodiscard]] bool flush_buffer();
  void write_all(std::string_view data);
  void close_fd() noexcept;

  static constexpr std::size_t kBufferSize = std::size_t{1} << 20;

  std::string path_;    // as given, for messages
  std::string target_;  // the file renamed over: symbolic links resolved
  std::string temp_path_;
  int fd_{-1};
  bool owns_fd_{true};  // false for standard output
  std::string buffer_;
  int write_errno_{0};
  bool finished_{false};  // finish() done: closed, the temporary file complete
};

/// The final target of `path` through any symbolic links (relative links resolved
/// against their own directory); `path` itself when it is not a link. Sets `err`
/// (ELOOP) when the links do not end.
[[nodiscard]] std::string resolve_links(const std::string& path, int& err);

}  // namespace spinroll::io
