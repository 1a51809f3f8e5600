// Output files that appear together and only when complete (io/staged_output.hpp), as
// spinroll report and spinroll campaign write theirs: files written beside their targets
// and finished files made in a temporary directory, moved into place by one commit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/io/staged_output.hpp"
#include "spinroll/io/temporary_files.hpp"

namespace spinroll::io {
namespace {

namespace fs = std::filesystem;

/// A fresh directory, removed with everything in it, that lists its whole tree.
class Scratch : public test::TempDir {
 public:
  /// The names in the directory and in its subdirectories, as "sub/name".
  [[nodiscard]] std::set<std::string> names() const {
    std::set<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(path()))
      out.insert(e.path().lexically_relative(path()).string());
    return out;
  }
};

/// A finished file made in `dir` under a registered temporary name, as a figure is.
std::string made_file(const Scratch& dir, const std::string& text) {
  std::string templ = dir.file(".figure.XXXXXX");
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  const int fd = create_temporary_file(name);
  EXPECT_GE(fd, 0);
  if (fd >= 0) {
    EXPECT_EQ(::write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
    ::close(fd);
  }
  return name.data();
}

TEST(StagedOutput, CommitMovesEveryStagedFileIntoPlace) {
  Scratch dir;
  test::write_file(dir.file("figure.png"), "old figure");
  StagedOutput out;
  ASSERT_FALSE(out.add(dir.file("runs.csv"), "runs"));
  ASSERT_FALSE(out.add(dir.file("summary.json"), "{}"));
  out.adopt(made_file(dir, "new figure"), dir.file("figure.png"));
  out.adopt(made_file(dir, "page"), dir.file("report.html"));
  // Nothing is in place before the commit: only temporaries and the old figure.
  EXPECT_FALSE(fs::exists(dir.file("runs.csv")));
  EXPECT_FALSE(fs::exists(dir.file("report.html")));
  EXPECT_EQ(test::read_file(dir.file("figure.png")), "old figure");

  ASSERT_FALSE(out.commit());
  EXPECT_EQ(dir.names(),
            (std::set<std::string>{"figure.png", "report.html", "runs.csv", "summary.json"}));
  EXPECT_EQ(test::read_file(dir.file("runs.csv")), "runs");
  EXPECT_EQ(test::read_file(dir.file("summary.json")), "{}");
  EXPECT_EQ(test::read_file(dir.file("figure.png")), "new figure");
  EXPECT_EQ(test::read_file(dir.file("report.html")), "page");
}

TEST(StagedOutput, WithoutCommitNothingAppearsAndTheTemporariesAreGone) {
  Scratch dir;
  test::write_file(dir.file("figure.png"), "old figure");
  {
    StagedOutput out;
    ASSERT_FALSE(out.add(dir.file("runs.csv"), "runs"));
    out.adopt(made_file(dir, "new figure"), dir.file("figure.png"));
    EXPECT_EQ(dir.names().size(), 3u);  // the old figure and two temporaries
  }
  EXPECT_EQ(dir.names(), std::set<std::string>{"figure.png"});
  EXPECT_EQ(test::read_file(dir.file("figure.png")), "old figure");
}

TEST(StagedOutput, ATargetThatIsNoRegularFileStopsTheCommitBeforeAnythingMoves) {
  Scratch dir;
  fs::create_directory(dir.file("report.html"));
  StagedOutput out;
  ASSERT_FALSE(out.add(dir.file("runs.csv"), "runs"));
  out.adopt(made_file(dir, "figure"), dir.file("figure.png"));
  out.adopt(made_file(dir, "page"), dir.file("report.html"));
  const auto e = out.commit();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, Error::Kind::io);
  EXPECT_EQ(e->file, dir.file("report.html"));
  out.discard();
  EXPECT_EQ(dir.names(), std::set<std::string>{"report.html"});
}

TEST(StagedOutput, ASymbolicLinkIsFollowedAndStays) {
  Scratch dir;
  test::write_file(dir.file("real.png"), "old");
  fs::create_symlink("real.png", dir.file("figure.png"));
  StagedOutput out;
  out.adopt(made_file(dir, "new"), dir.file("figure.png"));
  ASSERT_FALSE(out.commit());
  EXPECT_TRUE(fs::is_symlink(dir.file("figure.png")));
  EXPECT_EQ(test::read_file(dir.file("real.png")), "new");
  EXPECT_EQ(dir.names(), (std::set<std::string>{"figure.png", "real.png"}));
}

}  // namespace
}  // namespace spinroll::io
