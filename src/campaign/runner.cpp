#include "spinroll/campaign/runner.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <thread>

namespace spinroll::campaign {
namespace {

using io::io_error;

io::Error data_error(const std::string& path, std::string message) {
  io::Error e;
  e.file = path;
  e.message = std::move(message);
  return e;
}

std::string join(const std::string& dir, const std::string& name) {
  return dir.empty() || dir.back() == '/' ? dir + name : dir + "/" + name;
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

/// The results files of `dir` this campaign may have written: runs.csv, shard-*.csv and
/// journal*.csv, sorted by name.
std::vector<std::string> results_files(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!ends_with(name, ".csv")) continue;
    if (name == kRunsFile || starts_with(name, "shard-") || starts_with(name, "journal"))
      names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string hex(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

std::string shard_file(std::size_t shard, std::size_t shards) {
  return "shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".csv";
}

std::string journal_file(std::string_view tag) {
  return tag.empty() ? "journal.csv" : "journal-" + std::string(tag) + ".csv";
}

std::vector<std::size_t> shard_runs(std::size_t runs, std::size_t shard, std::size_t shards) {
  std::vector<std::size_t> out;
  for (std::size_t r = shard - 1; r < runs; r += shards) out.push_back(r);
  return out;
}

// ---------------------------------------------------------------------------------------

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<io::Error> Journal::open(const std::string& path, const std::string& header) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) return io_error(path, "cannot open the journal", errno);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) return io_error(path, "cannot read the journal's size", errno);
  if (st.st_size == 0) return append(header);
  return std::nullopt;
}

std::optional<io::Error> Journal::append(std::string_view line) {
  const std::lock_guard lock(mutex_);
  while (!line.empty()) {
    const ssize_t n = ::write(fd_, line.data(), line.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return io_error(path_, "cannot write the journal", errno);
    line.remove_prefix(static_cast<std::size_t>(n));
  }
  return std::nullopt;
}

void Journal::remove() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!path_.empty()) ::unlink(path_.c_str());
}

// ---------------------------------------------------------------------------------------

std::optional<io::Error> run_runs(const Campaign& c, const std::vector<std::size_t>& runs, int jobs,
                                  Journal* journal, const ProgressFn& progress,
                                  std::vector<Record>& records) {
  records.assign(runs.size(), Record{});
  std::atomic<std::size_t> next{0};
  std::mutex mutex;  // progress, the first error
  std::size_t done = 0;
  std::optional<io::Error> error;
  std::atomic<bool> stop{false};
  const RunOptions options{c.settle_s, c.nees_interval_s, c.diverged_deg};
  const auto work = [&] {
    for (;;) {
      if (stop.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= runs.size()) return;
      const std::size_t run = runs[i];
      const GridPoint& p = c.points[c.point_of(run)];
      const RunResult result = run_one(p.scenario, p.fields, c.seed_of(run), c.settings, options);
      // What the files hold, read back: the summary of a campaign run here is the same as
      // that of its shards merged.
      ResultsHeader h;
      std::vector<Record> back;
      const std::string line = format_record(make_record(c, run, result));
      if (auto e =
              parse_results(format_header(header_of(c)) + line, "(a run's line)", false, h, back);
          e || back.size() != 1) {
        const std::lock_guard lock(mutex);
        if (!error) error = e ? *e : data_error("(a run's line)", "not one record");
        stop = true;
        return;
      }
      records[i] = std::move(back.front());
      if (journal != nullptr)
        if (auto e = journal->append(line)) {
          const std::lock_guard lock(mutex);
          if (!error) error = e;
          stop = true;
          return;
        }
      const std::lock_guard lock(mutex);
      ++done;
      if (progress) progress(done, runs.size());
    }
  };
  const int n = std::clamp(jobs, 1, static_cast<int>(std::max<std::size_t>(runs.size(), 1)));
  std::vector<std::thread> threads;
  for (int t = 1; t < n; ++t) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (error) return error;
  return std::nullopt;
}

std::vector<RunResult> run_all(const Campaign& c, const std::vector<std::size_t>& runs, int jobs) {
  std::vector<RunResult> results(runs.size());
  std::atomic<std::size_t> next{0};
  const RunOptions options{c.settle_s, c.nees_interval_s, c.diverged_deg};
  const auto work = [&] {
    for (std::size_t i = next.fetch_add(1); i < runs.size(); i = next.fetch_add(1)) {
      const GridPoint& p = c.points[c.point_of(runs[i])];
      results[i] = run_one(p.scenario, p.fields, c.seed_of(runs[i]), c.settings, options);
    }
  };
  const int n = std::clamp(jobs, 1, static_cast<int>(std::max<std::size_t>(runs.size(), 1)));
  std::vector<std::thread> threads;
  for (int t = 1; t < n; ++t) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  return results;
}

// ---------------------------------------------------------------------------------------

std::optional<io::Error> prepare_directory(const std::string& dir,
                                           const std::vector<std::string>& figures) {
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) {
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
      return io_error(dir, "cannot create the campaign directory", errno);
  } else if (!std::filesystem::is_directory(dir, ec)) {
    io::Error e = data_error(dir, "not a directory");
    e.kind = io::Error::Kind::io;
    return e;
  }
  const std::string runs = join(dir, kRunsFile);
  bool ours = false;
  if (std::filesystem::exists(runs, ec)) {
    ResultsHeader h;
    std::vector<Record> records;
    if (auto e = read_results(runs, false, h, records)) {
      e->message += " (not overwritten)";
      return e;
    }
    ours = true;
  }
  if (!ours) {
    std::vector<std::string> names = {kSummaryJson, kSummaryCsv};
    names.insert(names.end(), figures.begin(), figures.end());
    for (const auto& name : names)
      if (std::filesystem::exists(join(dir, name), ec))
        return data_error(join(dir, name),
                          "exists without a campaign's runs.csv beside it: not overwritten");
  }
  return std::nullopt;
}

std::optional<io::Error> collect_done(const Campaign& c, const std::string& dir,
                                      std::map<std::size_t, Record>& done) {
  done.clear();
  std::map<std::vector<std::string>, std::size_t> point_of;
  for (std::size_t p = 0; p < c.points.size(); ++p) point_of.emplace(c.points[p].cells, p);
  std::map<std::uint64_t, std::size_t> seed_index;
  for (std::size_t s = 0; s < c.seeds.size(); ++s) seed_index.emplace(c.seeds[s], s);
  for (const auto& name : results_files(dir)) {
    const std::string path = join(dir, name);
    ResultsHeader h;
    std::vector<Record> records;
    const bool journal = starts_with(name, "journal");
    if (auto e = read_results(path, journal, h, records)) return e;
    if (h.fingerprint != c.fingerprint || h.grid_keys != c.grid_keys)
      return data_error(path,
                        "holds the results of another campaign (fingerprint " + hex(h.fingerprint) +
                            ", this campaign's " + hex(c.fingerprint) +
                            "): its scenario, configuration, grid keys or scoring keys differ; "
                            "use another directory, or remove the file");
    for (Record& r : records) {
      const auto p = point_of.find(r.cells);
      const auto s = seed_index.find(r.seed);
      if (p == point_of.end() || s == seed_index.end()) continue;
      r.run = p->second * c.seeds.size() + s->second;
      done.emplace(r.run, std::move(r));
    }
  }
  return std::nullopt;
}

std::optional<io::Error> collect_shards(const std::string& dir, ResultsHeader& header,
                                        std::vector<Record>& records) {
  records.clear();
  std::vector<std::string> names;
  for (const auto& n : results_files(dir))
    if (starts_with(n, "shard-")) names.push_back(n);
  if (names.empty()) {
    io::Error e = data_error(dir, "no shard files (shard-K-of-N.csv) to merge");
    e.kind = io::Error::Kind::io;
    return e;
  }
  std::set<std::size_t> seen_shards;
  std::set<std::size_t> seen_runs;
  bool first = true;
  for (const auto& name : names) {
    const std::string path = join(dir, name);
    ResultsHeader h;
    std::vector<Record> rs;
    if (auto e = read_results(path, false, h, rs)) return e;
    if (h.shards == 0)
      return data_error(path, "is not a shard's file (its campaign line has no shard=K/N)");
    if (name != shard_file(h.shard, h.shards))
      return data_error(path, "holds shard " + std::to_string(h.shard) + " of " +
                                  std::to_string(h.shards) + ": its name should be " +
                                  shard_file(h.shard, h.shards));
    if (first) {
      header = h;
      first = false;
    } else if (h.fingerprint != header.fingerprint || h.shards != header.shards ||
               h.runs != header.runs || h.grid_keys != header.grid_keys ||
               h.settle_s != header.settle_s || h.nees_interval_s != header.nees_interval_s) {
      return data_error(
          path, "is a shard of another campaign or another split than " + join(dir, names.front()));
    }
    const std::size_t expected = shard_runs(h.runs, h.shard, h.shards).size();
    if (rs.size() != expected)
      return data_error(path, "holds " + std::to_string(rs.size()) + " runs, shard " +
                                  std::to_string(h.shard) + " of " + std::to_string(h.shards) +
                                  " has " + std::to_string(expected));
    for (Record& r : rs) {
      if (r.run % h.shards != h.shard - 1 || !seen_runs.insert(r.run).second)
        return data_error(path, "run " + std::to_string(r.run) + " does not belong to shard " +
                                    std::to_string(h.shard) + " or comes twice");
      records.push_back(std::move(r));
    }
    seen_shards.insert(h.shard);
  }
  std::string missing;
  for (std::size_t k = 1; k <= header.shards; ++k)
    if (!seen_shards.count(k))
      missing += (missing.empty() ? "" : ", ") + shard_file(k, header.shards);
  if (!missing.empty()) {
    io::Error e = data_error(dir, "shards missing: " + missing);
    e.kind = io::Error::Kind::io;
    return e;
  }
  std::sort(records.begin(), records.end(),
            [](const Record& a, const Record& b) { return a.run < b.run; });
  header.shard = 0;
  header.shards = 0;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------

std::optional<io::Error> add_results(const std::string& dir, const ResultsHeader& header,
                                     const std::vector<Record>& records, io::StagedOutput& outputs,
                                     std::vector<PointSummary>& points) {
  std::string text = format_header(header);
  for (const Record& r : records) text += format_record(r);
  if (header.shards > 0)
    return outputs.add(join(dir, shard_file(header.shard, header.shards)), text);
  if (auto e = outputs.add(join(dir, kRunsFile), text)) return e;
  points = summarise(header, records);
  if (auto e = outputs.add(join(dir, kSummaryJson), summary_json(header, points))) return e;
  return outputs.add(join(dir, kSummaryCsv), summary_csv(header, points));
}

}  // namespace spinroll::campaign
