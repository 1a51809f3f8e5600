#include "spinroll/io/temporary_files.hpp"

#include <fcntl.h>
#include <stdlib.h>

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
  bool stopping{false};  // remove_temporaries() has run: nothing new is created
};

Registry& registry() {
  static Registry* r = new Registry;  // never destroyed: usable until the process ends
  return *r;
}

/// Removes a directory tree that another thread may still be writing into: moved aside
/// first, so that no new file can be created in it by its name, then removed until it
/// is gone.
void remove_tree(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::string doomed = path + ".rm";
  if (std::rename(path.c_str(), doomed.c_str()) != 0) doomed = path;
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::remove_all(doomed, ec);
    if (!fs::exists(fs::symlink_status(doomed, ec))) return;
  }
}

}  // namespace

void register_temporary(const std::string& path, bool directory) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  r.paths.emplace_back(path, directory);
}

int create_temporary_file(std::vector<char>& name) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  if (r.stopping) {
    errno = ECANCELED;
    return -1;
  }
  const int fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd >= 0) r.paths.emplace_back(std::string(name.data()), false);
  return fd;
}

bool create_temporary_directory(std::vector<char>& name) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  if (r.stopping) {
    errno = ECANCELED;
    return false;
  }
  if (::mkdtemp(name.data()) == nullptr) return false;
  r.paths.emplace_back(std::string(name.data()), true);
  return true;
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
  if (r.stopping) return ECANCELED;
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
  r.stopping = true;
  for (const auto& [path, directory] : r.paths) {
    if (directory) {
      remove_tree(path);
    } else {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  }
  r.paths.clear();
}

}  // namespace spinroll::io
