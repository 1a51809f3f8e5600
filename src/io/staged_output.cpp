#include "spinroll/io/staged_output.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "spinroll/io/temporary_files.hpp"

namespace spinroll::io {
namespace {

/// The directory `path` names a file in ("." for a bare name).
std::string directory_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

StagedOutput::~StagedOutput() {
  discard();
}

std::optional<Error> StagedOutput::add(const std::string& path, std::string_view text) {
  auto f = std::make_unique<AtomicFile>();
  if (auto e = f->open(path)) return e;
  // A FIFO, a device or standard output would get the text before commit(), and could
  // not take it back: one of several outputs that appear together must be a file.
  if (f->in_place()) return io_error(path, "the output is not a regular file", EINVAL);
  f->write(text);
  files_.push_back(std::move(f));
  return std::nullopt;
}

void StagedOutput::adopt(const std::string& made, const std::string& target) {
  adopted_.push_back({made, target, {}});
}

std::optional<Error> StagedOutput::check(Adopted& a) const {
  int err = 0;
  a.resolved = resolve_links(a.target, err);
  if (err != 0) return io_error(a.target, "cannot resolve the output's symbolic links", err);
  struct stat st {};
  if (::stat(a.resolved.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return io_error(a.target, "cannot write the output", EISDIR);
    // A FIFO or a device would be replaced by the rename, not written to.
    if (!S_ISREG(st.st_mode))
      return io_error(a.target, "cannot replace the output (not a regular file)", EINVAL);
  } else if (errno != ENOENT) {
    return io_error(a.target, "cannot write the output", errno);
  }
  // A rename does not cross file systems: found out here, before anything has moved.
  struct stat made {
  }, dir{};
  if (::stat(a.made.c_str(), &made) != 0)
    return io_error(a.target, "cannot move the output file into place", errno);
  if (::stat(directory_of(a.resolved).c_str(), &dir) != 0)
    return io_error(a.target, "cannot move the output file into place", errno);
  if (made.st_dev != dir.st_dev)
    return io_error(a.target, "cannot move the output file into place", EXDEV);
  return std::nullopt;
}

std::optional<Error> StagedOutput::commit() {
  // Everything that can fail before a file moves is done first: every written file
  // finished (its write errors known: a full device), every adopted file's target
  // checked. Only then are they renamed.
  for (auto& f : files_)
    if (auto e = f->finish()) return e;
  for (Adopted& a : adopted_)
    if (auto e = check(a)) return e;
  for (auto& f : files_)
    if (auto e = f->commit()) return e;
  for (Adopted& a : adopted_) {
    // Renamed and forgotten as one step: a signal finds it either staged or in place.
    if (const int err = rename_temporary(a.made, a.resolved); err != 0)
      return io_error(a.target, "cannot move the output file into place", err);
    a.made.clear();
  }
  files_.clear();
  adopted_.clear();
  return std::nullopt;
}

void StagedOutput::discard() noexcept {
  files_.clear();  // each AtomicFile removes its temporary file
  for (const Adopted& a : adopted_) {
    if (a.made.empty()) continue;
    ::unlink(a.made.c_str());
    release_temporary(a.made);
  }
  adopted_.clear();
}

}  // namespace spinroll::io
