#include "spinroll/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace spinroll::io {
namespace {

Error io_error(const std::string& path, const std::string& what, int err) {
  Error e;
  e.kind = Error::Kind::io;
  e.file = path;
  e.message = what + ": " + std::strerror(err);
  return e;
}
}  // namespace

AtomicFile::~AtomicFile() { discard(); }

std::optional<Error> AtomicFile::open(const std::string& path) {
  path_ = path;
  std::string templ = path + ".tmp.XXXXXX";
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) return io_error(path, "cannot create the output file", errno);
  temp_path_ = name.data();
  // mkstemp creates 0600; give the file the permissions a plain creation would get.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd_, 0666 & ~mask);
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
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

bool AtomicFile::flush_buffer() {
  write_all(buffer_);
  buffer_.clear();
  return write_errno_ == 0;
}

std::optional<Error> AtomicFile::commit() {
  if (fd_ < 0) return io_error(path_, "output file not open", EBADF);
  if (!flush_buffer()) {
    const int err = write_errno_;
    discard();
    return io_error(path_, "cannot write the output file", err);
  }
  if (::close(fd_) != 0) {
    const int err = errno;
    fd_ = -1;
    discard();
    return io_error(path_, "cannot write the output file", err);
  }
  fd_ = -1;
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    discard();
    return io_error(path_, "cannot move the output file into place", err);
  }
  temp_path_.clear();
  return std::nullopt;
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!temp_path_.empty()) {
    ::unlink(temp_path_.c_str());
    temp_path_.clear();
  }
  buffer_.clear();
}

}  // namespace spinroll::io
