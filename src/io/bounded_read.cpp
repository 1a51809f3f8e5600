#include "spinroll/io/bounded_read.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace spinroll::io {

std::optional<Error> read_bounded(const std::string& path, std::size_t max_bytes,
                                  const std::string& what, std::string& out) {
  const std::string name = path == "-" ? "<stdin>" : path;
  const auto failure = [&](const std::string& message, int err) {
    Error e;
    e.kind = Error::Kind::io;
    e.file = name;
    e.message = message + ": " + std::strerror(err);
    return e;
  };
  const int fd = path == "-" ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return failure("cannot open", errno);
  out.clear();
  std::optional<Error> error;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      error = failure("read error", errno);
      break;
    }
    if (n == 0) break;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes) {
      Error e;
      e.file = name;
      e.message = "larger than " + std::to_string(max_bytes >> 20) + " MiB: not " + what;
      error = e;
      break;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  if (fd != STDIN_FILENO) ::close(fd);
  if (error) out.clear();
  return error;
}

}  // namespace spinroll::io
