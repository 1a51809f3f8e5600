// A set of output files that appear together, and only once every one is complete. Each
// is made under a temporary name first, registered with io/temporary_files.hpp so that a
// signal handler removes it: a file written through an AtomicFile beside its target
// (add), or a finished file made elsewhere (adopt: a registered temporary file, or one in
// a registered temporary directory, on the target's file system). commit() moves them
// into place, the written ones first, then the adopted ones in the order they were
// adopted (so that a page naming the others can come last). Without commit() (an error,
// an exception) every temporary is removed and every target is left as it was.
// The targets follow AtomicFile's rules (atomic_file.hpp): a symbolic link is followed
// and stays. An adopted file keeps its own permissions and replaces only a regular file
// (or a name not taken yet); commit() checks every adopted file's target before it moves
// anything.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::io {

class StagedOutput {
 public:
  StagedOutput() = default;
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  /// Writes `text` to a temporary file that becomes `path` on commit().
  [[nodiscard]] std::optional<Error> add(const std::string& path, std::string_view text);
  /// The finished file `made` (a temporary of ours), renamed to `target` on commit();
  /// from now on it is this output's: removed without commit().
  void adopt(const std::string& made, const std::string& target);
  /// Moves every staged file into place: first every written file is finished (its write
  /// errors known) and every adopted file's target checked, then they are renamed. An
  /// error stops it; the files not moved yet stay temporaries (removed by discard() or the
  /// destructor), and before the renames none has moved.
  [[nodiscard]] std::optional<Error> commit();
  /// Removes every temporary not moved into place; the targets are untouched.
  void discard() noexcept;

 private:
  struct Adopted {
    std::string made;
    std::string target;    // as given, for messages
    std::string resolved;  // through its symbolic links
  };
  [[nodiscard]] std::optional<Error> check(Adopted& a) const;

  std::vector<std::unique_ptr<AtomicFile>> files_;
  std::vector<Adopted> adopted_;
};

}  // namespace spinroll::io
