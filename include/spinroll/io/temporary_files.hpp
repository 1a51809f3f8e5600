// The temporary files and directories that spinroll is writing, so that a program
// stopped by a signal can remove them before it ends. Writers register a temporary path
// when they create it and release it once it is renamed into place or removed; the
// command-line front end calls remove_temporaries() from its signal handling.
#pragma once

#include <string>
#include <vector>

namespace spinroll::io {

/// Records `path` (a file, or with `directory` a directory tree) as temporary.
void register_temporary(const std::string& path, bool directory = false);
/// mkostemp(`name`, O_CLOEXEC) with the new file registered in the same step, so that no
/// signal can come between the two: the descriptor, or -1 with errno (ECANCELED once
/// remove_temporaries() has run).
[[nodiscard]] int create_temporary_file(std::vector<char>& name);
/// mkdtemp(`name`), registered likewise; false with errno on failure.
[[nodiscard]] bool create_temporary_directory(std::vector<char>& name);
/// Forgets `path`: it was committed (renamed into place) or already removed.
void release_temporary(const std::string& path);
/// Renames the temporary `path` to `target` while no removal can run, and forgets it
/// once renamed. Returns 0 or the rename's errno.
[[nodiscard]] int rename_temporary(const std::string& path, const std::string& target);
/// Removes every registered temporary file and directory, and refuses new ones from then
/// on; safe to call from any thread, also while another writes into a registered
/// directory.
void remove_temporaries() noexcept;

}  // namespace spinroll::io
