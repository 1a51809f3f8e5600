#include "spinroll/io/atomic_file.hpp"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "spinroll/io/temporary_files.hpp"

namespace spinroll::io {
namespace {

// The temporary file's suffix; mkstemp replaces the X's.
constexpr std::string_view kTempSuffix = ".tmp.XXXXXX";
// The longest file name most file systems take (NAME_MAX on Linux).
constexpr std::size_t kNameMax = 255;

/// `target`'s temporary name template: in the same directory, its file name shortened
/// when needed so that the suffix still fits in a file name.
std::string temp_template(const std::string& target) {
  const std::size_t slash = target.find_last_of('/');
  const std::size_t start = slash == std::string::npos ? 0 : slash + 1;
  std::string dir = target.substr(0, start);
  std::string name = target.substr(start);
  if (name.size() + kTempSuffix.size() > kNameMax) name.resize(kNameMax - kTempSuffix.size());
  return dir + name + std::string(kTempSuffix);
}

}  // namespace

std::string resolve_links(const std::string& path, int& err) {
  err = 0;
  std::string p = path;
  for (int depth = 0; depth < 40; ++depth) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::vector<char> buf(static_cast<std::size_t>(PATH_MAX) + 1);
    const ssize_t n = ::readlink(p.c_str(), buf.data(), buf.size() - 1);
    if (n < 0) return p;
    const std::string link(buf.data(), static_cast<std::size_t>(n));
    if (!link.empty() && link.front() == '/') {
      p = link;
    } else {
      const std::size_t slash = p.find_last_of('/');
      p = slash == std::string::npos ? link : p.substr(0, slash + 1) + link;
    }
  }
  err = ELOOP;
  return p;
}

AtomicFile::~AtomicFile() {
  discard();
}

std::optional<Error> AtomicFile::open(const std::string& path) {
  path_ = path;
  write_errno_ = 0;
  if (path == "-") {
    fd_ = STDOUT_FILENO;
    owns_fd_ = false;
    return std::nullopt;
  }
  int err = 0;
  target_ = resolve_links(path, err);
  if (err != 0) return io_error(path, "cannot resolve the output's symbolic links", err);
  struct stat st {};
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (exists && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
    // Written in place: neither can be replaced by a file.
    fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) return io_error(path, "cannot open the output", errno);
    owns_fd_ = true;
    return std::nullopt;
  }
  if (exists && S_ISDIR(st.st_mode)) return io_error(path, "cannot write the output", EISDIR);
  if (exists && !S_ISREG(st.st_mode))
    return io_error(path, "cannot write the output (not a regular file, FIFO or character device)",
                    EINVAL);
  // A file the user may not write is not replaced either (as cp and the shell refuse it):
  // the rename would go through, since it needs only the directory.
  if (exists && ::access(target_.c_str(), W_OK) != 0)
    return io_error(path, "cannot write the output", errno);
  std::string templ = temp_template(target_);
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  fd_ = create_temporary_file(name);
  if (fd_ < 0) return io_error(path, "cannot create the output file", errno);
  owns_fd_ = true;
  temp_path_ = name.data();
  // mkstemp creates 0600: give the file the permissions of the file it replaces, or
  // those a plain creation would get.
  if (exists) {
    ::fchmod(fd_, st.st_mode & 07777);
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd_, 0666 & ~mask);
  }
  buffer_.reserve(kBufferSize + (kBufferSize >> 4));
  return std::nullopt;
}

void AtomicFile::write(std::string_view data) {
  if (data.size() >= kBufferSize / 4) {
    // Large pieces go straight to the file, after what is buffered: no extra copy.
    (void)flush_buffer();
    write_all(data);
    return;
  }
  buffer_.append(data);
  if (buffer_.size() >= kBufferSize) (void)flush_buffer();
}

void AtomicFile::write_all(std::string_view data) {
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0 && write_errno_ == 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      write_errno_ = errno;
      break;
    }
    if (n == 0) {
      write_errno_ = ENOSPC;
      break;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

bool AtomicFile::flush_buffer() {
  if (fd_ < 0) {
    if (write_errno_ == 0) write_errno_ = EBADF;
  } else {
    write_all(buffer_);
  }
  buffer_.clear();
  return write_errno_ == 0;
}

void AtomicFile::close_fd() noexcept {
  if (fd_ >= 0 && owns_fd_) ::close(fd_);
  fd_ = -1;
}

std::optional<Error> AtomicFile::finish() {
  if (finished_) return std::nullopt;
  if (fd_ < 0) return io_error(path_, "output file not open", EBADF);
  if (!flush_buffer()) {
    const int err = write_errno_;
    discard();
    return io_error(path_, "cannot write the output file", err);
  }
  if (temp_path_.empty()) {
    // In place: standard output stays open; a device or FIFO is closed.
    const int closed = owns_fd_ ? ::close(fd_) : 0;
    const int err = errno;
    fd_ = -1;
    if (closed != 0) return io_error(path_, "cannot write the output", err);
    finished_ = true;
    return std::nullopt;
  }
  if (::close(fd_) != 0) {
    const int err = errno;
    fd_ = -1;
    discard();
    return io_error(path_, "cannot write the output file", err);
  }
  fd_ = -1;
  finished_ = true;
  return std::nullopt;
}

std::optional<Error> AtomicFile::commit() {
  if (auto e = finish()) return e;
  finished_ = false;                            // committed: a further commit() finds nothing open
  if (temp_path_.empty()) return std::nullopt;  // in place: written and closed
  if (const int err = rename_temporary(temp_path_, target_); err != 0) {
    discard();
    return io_error(path_, "cannot move the output file into place", err);
  }
  temp_path_.clear();
  return std::nullopt;
}

void AtomicFile::discard() noexcept {
  close_fd();
  finished_ = false;
  if (!temp_path_.empty()) {
    ::unlink(temp_path_.c_str());
    release_temporary(temp_path_);
    temp_path_.clear();
  }
  buffer_.clear();
}

}  // namespace spinroll::io
