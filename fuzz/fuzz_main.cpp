// libFuzzer entry point of one target, chosen at build time (SPINROLL_FUZZ_TARGET).
#include <cstdio>
#include <cstdlib>

#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (const auto finding = spinroll::fuzz::SPINROLL_FUZZ_TARGET(data, size)) {
    std::fprintf(stderr, "spinroll fuzz target " SPINROLL_FUZZ_NAME ": %s\n", finding->c_str());
    std::abort();
  }
  return 0;
}
