// Files removed when the process is interrupted (SIGINT, SIGTERM, SIGHUP): an output's
// temporary file, say, that would otherwise be left behind, since a signal's default
// action ends the process without unwinding. The handler removes the registered files,
// then lets the signal end the process as it would have.
#pragma once

#include <string>

namespace spinroll::cli {

/// Installs the handler (once; later calls do nothing).
void remove_files_on_interrupt();

/// Registers `path` for removal on an interrupt for as long as it lives.
class RemoveOnInterrupt {
 public:
  explicit RemoveOnInterrupt(const std::string& path) noexcept;
  ~RemoveOnInterrupt();
  RemoveOnInterrupt(const RemoveOnInterrupt&) = delete;
  RemoveOnInterrupt& operator=(const RemoveOnInterrupt&) = delete;

 private:
  int slot_{-1};
};

}  // namespace spinroll::cli
