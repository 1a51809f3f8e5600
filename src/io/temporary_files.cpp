#include "spinroll/io/temporary_files.hpp"

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <utility>
#include <vector>

namespace spinroll::io {
namespace {

struct Registry {
  std::mutex mutex;
  std::vector<std::pair<std::string, bool>> paths;  // path, is a directory
};

Registry& registry() {
  static Registry* r = new Registry;  // never destroyed: usable until the process ends
  return *r;
}

}  // namespace

void register_temporary(const std::string& path, bool directory) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  r.paths.emplace_back(path, directory);
}

void release_temporary(const std::string& path) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  for (auto it = r.paths.begin(); it != r.paths.end(); ++it) {
    if (it->first == path) {
      r.paths.erase(it);
      return;
    }
  }
}

int rename_temporary(const std::string& path, const std::string& target) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  if (std::rename(path.c_str(), target.c_str()) != 0) return errno;
  for (auto it = r.paths.begin(); it != r.paths.end(); ++it) {
    if (it->first == path) {
      r.paths.erase(it);
      break;
    }
  }
  return 0;
}

void remove_temporaries() noexcept {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  for (const auto& [path, directory] : r.paths) {
    std::error_code ec;
    if (directory)
      std::filesystem::remove_all(path, ec);
    else
      std::filesystem::remove(path, ec);
  }
  r.paths.clear();
}

}  // namespace spinroll::io
