// The file arguments of a command: "-" for standard input or output, outputs that must
// not be one of the inputs, standard input copied once for commands that read a file
// more than once, and the signals that must not leave temporary files behind.
#pragma once

#include <string>
#include <vector>

namespace spinroll::cli {

/// Blocks SIGINT, SIGTERM and SIGHUP in every thread and handles them in a thread of
/// their own: it removes the temporary files and directories being written
/// (io/temporary_files.hpp), then ends the process by the signal's default action.
/// Ignores SIGPIPE, so a closed pipe is a write error that removes them too.
/// Call first in main(), before any thread starts.
void handle_signals();

/// The display name of standard input in messages.
inline constexpr const char* kStdinName = "<stdin>";

/// Checks the file arguments before anything is read: at most one input is "-" (standard
/// input is read once), and no output is one of the inputs (the same device and inode,
/// through links, hard links and standard output redirected to it). Empty names are
/// options not given. Prints the error and returns kUsage, or returns kOk.
[[nodiscard]] int check_files(const std::vector<std::string>& inputs,
                              const std::vector<std::string>& outputs);

/// For a command that reads its inputs more than once: an input "-" is copied once into
/// a temporary file, whose name replaces it (and reads as "<stdin>" in messages, through
/// report()). The copy is removed at exit and on the signals above. Prints the error and
/// returns kFailure, or returns kOk.
[[nodiscard]] int copy_stdin(std::vector<std::string*> inputs);

/// The name to show for `path` in messages ("<stdin>" for a copy of standard input).
[[nodiscard]] std::string display_name(const std::string& path);

}  // namespace spinroll::cli

#include <CLI/CLI.hpp>

namespace spinroll::cli {

/// The warning about a log's unknown columns: "FILE: ignoring unknown columns: a, b, ...",
/// at most ten names of at most 32 characters each, then how many more.
[[nodiscard]] std::string unknown_columns_message(const std::string& file,
                                                  const std::vector<std::string>& unknown);

/// Prints the warning about a log's unknown columns, if it has any.
void warn_unknown(const std::string& file, const std::vector<std::string>& unknown);

/// The help text of a figure's -o option.
inline constexpr const char* kFigureOutputHelp =
    "Figure to write: .png, .svg or .pdf (the extension picks the format); - for PNG on "
    "standard output";
/// check_files() for a figure's inputs and output, and the output's extension: an
/// extension other than .png, .svg and .pdf is a usage error. Prints the error and
/// returns kUsage, or returns kOk.
[[nodiscard]] int check_figure_files(const std::vector<std::string>& inputs,
                                     const std::string& output);

/// Checks --zoom T0:T1 (report::parse_zoom).
[[nodiscard]] CLI::Validator zoom_validator();
/// A whole number of at least 1.
[[nodiscard]] CLI::Validator count_validator();
/// A number option's check: a finite decimal number (not nan or inf).
[[nodiscard]] CLI::Validator finite_number();
/// A number option's check: 0 or more ("NONNEGATIVE"), or above 0 ("POSITIVE"), said in a
/// line (CLI11's own checks print the range's end, 1.8e308, with 309 digits).
[[nodiscard]] CLI::Validator non_negative();
[[nodiscard]] CLI::Validator positive();
/// An unsigned integer option's check: decimal digits only (no sign), at most 2^64 - 1.
[[nodiscard]] CLI::Validator unsigned_integer();

}  // namespace spinroll::cli
