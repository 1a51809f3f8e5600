#include "interrupt.hpp"

#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>

namespace spinroll::cli {
namespace {

// A few fixed slots: the handler may only read memory that nothing frees, and call
// async-signal-safe functions (unlink, signal, raise).
constexpr int kSlots = 8;
struct Slot {
  std::atomic<bool> used{false};
  std::atomic<bool> armed{false};
  char path[PATH_MAX]{};
};
std::array<Slot, kSlots> slots;
std::atomic<bool> installed{false};

// SIG_DFL and SIG_IGN are old-style casts in the C headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
const auto default_action = SIG_DFL;
const auto ignored_action = SIG_IGN;
#pragma GCC diagnostic pop

void on_interrupt(int sig) {
  for (Slot& s : slots)
    if (s.armed.load()) ::unlink(s.path);
  // The signal's default action: it ends the process once the handler returns.
  struct sigaction action {};
  action.sa_handler = default_action;
  sigemptyset(&action.sa_mask);
  ::sigaction(sig, &action, nullptr);
  ::raise(sig);
}

}  // namespace

void remove_files_on_interrupt() {
  if (installed.exchange(true)) return;
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    // A signal the caller ignores (nohup, a background job's SIGINT) stays ignored.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == ignored_action) continue;
    ::sigaction(sig, &action, nullptr);
  }
}

RemoveOnInterrupt::RemoveOnInterrupt(const std::string& path) noexcept {
  if (path.empty() || path.size() >= PATH_MAX) return;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!slots[static_cast<std::size_t>(i)].used.compare_exchange_strong(expected, true)) continue;
    Slot& s = slots[static_cast<std::size_t>(i)];
    std::memcpy(s.path, path.c_str(), path.size() + 1);
    s.armed.store(true);
    slot_ = i;
    return;
  }
}

RemoveOnInterrupt::~RemoveOnInterrupt() {
  if (slot_ < 0) return;
  Slot& s = slots[static_cast<std::size_t>(slot_)];
  s.armed.store(false);
  s.used.store(false);
}

}  // namespace spinroll::cli
