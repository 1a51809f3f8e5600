// spinroll campaign CAMPAIGN.toml -o DIR [-j N] [--shard K/N]
// spinroll campaign merge DIR
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <thread>

#include "campaign_mpi.hpp"
#include "common.hpp"
#include "files.hpp"
#include "spinroll/campaign/campaign.hpp"
#include "spinroll/campaign/results.hpp"
#include "spinroll/campaign/runner.hpp"
#include "spinroll/io/staged_output.hpp"
#include "spinroll/report/campaign_figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::cli {
namespace {

using campaign::PointSummary;
using campaign::Record;
using campaign::ResultsHeader;

struct CampaignOptions {
  std::string file;
  std::string dir;
  int jobs{0};
  std::string shard;
  std::string merge_dir;
};

using report::kNeesFigure;
using report::kRmsFigure;

/// "K/N" with 1 <= K <= N.
bool parse_shard(const std::string& text, std::size_t& k, std::size_t& n) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return false;
  char* end = nullptr;
  const unsigned long long a = std::strtoull(text.c_str(), &end, 10);
  if (end != text.c_str() + slash) return false;
  const unsigned long long b = std::strtoull(text.c_str() + slash + 1, &end, 10);
  if (*end != '\0' || slash + 1 == text.size() || a < 1 || a > b) return false;
  k = a;
  n = b;
  return true;
}

/// The shard from a Slurm job array: task ID minus the array's first ID, plus one, of the
/// task count. Empty when not in an array.
std::optional<std::string> slurm_shard() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (id == nullptr || count == nullptr) return std::nullopt;
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const long long k = std::atoll(id) - (min ? std::atoll(min) : 0) + 1;
  return std::to_string(k) + "/" + count;
}

/// "12/600 runs, 5.1 runs/s, 1 min 55 s left" on one terminal line, at most 5 times a second.
class ProgressLine {
 public:
  explicit ProgressLine(std::string what) : what_(std::move(what)), start_(Clock::now()) {}
  void show(std::size_t done, std::size_t total) {
    const auto now = Clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0 ? static_cast<double>(done) / s : 0.0;
    char line[160];
    if (rate > 0 && done < total) {
      const double left = static_cast<double>(total - done) / rate;
      std::snprintf(line, sizeof line, "\r%s%zu/%zu runs, %.3g runs/s, %s left   ", what_.c_str(),
                    done, total, rate, duration(left).c_str());
    } else {
      std::snprintf(line, sizeof line, "\r%s%zu/%zu runs, %.3g runs/s   ", what_.c_str(), done,
                    total, rate);
    }
    std::fputs(line, stderr);
    shown_ = true;
  }
  void end() {
    if (shown_) std::fputs("\n", stderr);
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static std::string duration(double s) {
    char buf[48];
    if (s < 60)
      std::snprintf(buf, sizeof buf, "%.0f s", s);
    else if (s < 3600)
      std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s / 60),
                    static_cast<int>(s) % 60);
    else
      std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s / 3600),
                    static_cast<int>(s / 60) % 60);
    return buf;
  }
  std::string what_;
  Clock::time_point start_;
  Clock::time_point last_{};
  bool shown_{false};
};

/// Writes the outputs of a whole campaign (or a shard's file) into `dir`, all or nothing.
int write_outputs(const std::string& dir, const ResultsHeader& header,
                  const std::vector<Record>& records) {
  io::StagedOutput outputs;
  std::vector<PointSummary> points;
  if (auto e = campaign::add_results(dir, header, records, outputs, points)) return report(*e);
  report::TempDir figures;
  if (header.shards == 0) {
    if (auto e = figures.create(".spinroll-campaign.", dir)) {
      print_error(*e);
      return kFailure;
    }
    std::vector<std::string> drawn;
    if (const int code =
            print_outcome(report::draw_campaign_figures(header, points, figures, drawn));
        code != kOk)
      return code;
    for (const std::string& name : drawn) outputs.adopt(figures.file(name), dir + "/" + name);
  }
  if (auto e = outputs.commit()) return report(*e);
  return kOk;
}

/// Removes the journals of this kind of run, `tag` ("" or "shard-K-of-N"): the one of a
/// single process and those of its MPI ranks (`-rank-R`); other shards' stay.
void remove_journals(const std::string& dir, const std::string& tag) {
  const std::string stem = tag.empty() ? "journal" : "journal-" + tag;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const bool csv = name.size() > 4 && name.substr(name.size() - 4) == ".csv";
    if (name == stem + ".csv" || (csv && name.rfind(stem + "-rank-", 0) == 0))
      std::filesystem::remove(entry.path(), ec);
  }
}

int run_campaign(const CampaignOptions& o) {
  const int launched = mpi::launched_size();
  if (launched > 1 && !mpi::available()) {
    print_error(
        "campaign: started by an MPI launcher with " + std::to_string(launched) +
        " processes, but this spinroll was built without MPI (install libopenmpi-dev and build "
        "again); nothing run");
    return kFailure;
  }
  mpi::World world;
  const bool root = world.rank() == 0;
  // Every rank reads the campaign (its checks are the same everywhere); rank 0 reports.
  campaign::Campaign c;
  if (auto e = campaign::load_campaign(o.file, default_wmm_file(), c)) {
    const int code =
        root ? report(*e) : (e->kind == io::Error::Kind::data ? kInvalidData : kFailure);
    return world.max(code);
  }
  std::size_t shard = 0, shards = 0;
  std::string shard_text = o.shard;
  if (shard_text.empty())
    if (auto s = slurm_shard()) shard_text = *s;
  if (!shard_text.empty() && !parse_shard(shard_text, shard, shards)) {
    if (root)
      print_error("campaign: --shard (or SLURM_ARRAY_TASK_*) must be K/N with 1 <= K <= N, not " +
                  shard_text);
    return world.max(kUsage);
  }
  const ResultsHeader header = campaign::header_of(c, shard, shards);

  // Rank 0: the directory, the runs already made, the runs to make.
  std::vector<std::uint64_t> pending;
  std::map<std::size_t, Record> done;
  int code = kOk;
  if (root) {
    if (auto e = campaign::prepare_directory(o.dir, {kRmsFigure, kNeesFigure}))
      code = report(*e);
    else if (auto e2 = campaign::collect_done(c, o.dir, done))
      code = report(*e2);
    if (code == kOk) {
      const std::vector<std::size_t> mine = shards ? campaign::shard_runs(c.runs(), shard, shards)
                                                   : campaign::shard_runs(c.runs(), 1, 1);
      for (const std::size_t r : mine)
        if (!done.count(r)) pending.push_back(r);
    }
  }
  code = world.broadcast(code);
  if (code != kOk) return code;
  world.broadcast(pending);

  // This rank's share of the pending runs, on -j threads, each line into its journal.
  std::vector<std::size_t> share;
  for (std::size_t i = static_cast<std::size_t>(world.rank()); i < pending.size();
       i += static_cast<std::size_t>(world.size()))
    share.push_back(pending[i]);
  std::string tag =
      shards ? "shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) : "";
  if (world.active())
    tag += (tag.empty() ? "" : "-") + std::string("rank-") + std::to_string(world.rank());
  const int jobs = o.jobs > 0 ? o.jobs
                   : world.active()
                       ? 1
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  campaign::Journal journal;
  std::vector<Record> made;
  const auto t0 = std::chrono::steady_clock::now();
  if (!share.empty()) {
    if (auto e = journal.open(o.dir + "/" + campaign::journal_file(tag),
                              campaign::format_header(header)))
      code = report(*e);
  }
  if (code == kOk && !share.empty()) {
    const bool show = root && show_progress();
    ProgressLine line(world.active()
                          ? "spinroll campaign, rank 0 of " + std::to_string(world.size()) + ": "
                          : "spinroll campaign: ");
    campaign::ProgressFn progress;
    if (show) progress = [&line](std::size_t d, std::size_t t) { line.show(d, t); };
    const auto e = campaign::run_runs(c, share, jobs, &journal, progress, made);
    line.end();
    if (e) code = report(*e);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  code = world.max(code);
  if (code != kOk) return code;

  // Rank 0 gathers every rank's lines, completes the set and writes the outputs.
  std::string text;
  for (const Record& r : made) text += campaign::format_record(r);
  const std::vector<std::string> texts = world.gather(text);
  if (root) {
    for (std::size_t r = 1; r < texts.size(); ++r) {
      ResultsHeader h;
      std::vector<Record> theirs;
      if (auto e = campaign::parse_results(campaign::format_header(header) + texts[r],
                                           "(the lines of rank " + std::to_string(r) + ")", false,
                                           h, theirs)) {
        code = report(*e);
        break;
      }
      for (Record& rec : theirs) made.push_back(std::move(rec));
    }
    if (code == kOk) {
      for (Record& rec : made) done[rec.run] = std::move(rec);
      std::vector<Record> records;
      const std::vector<std::size_t> wanted = shards ? campaign::shard_runs(c.runs(), shard, shards)
                                                     : campaign::shard_runs(c.runs(), 1, 1);
      for (const std::size_t r : wanted) records.push_back(done.at(r));
      code = write_outputs(o.dir, header, records);
      if (code == kOk) {
        // The journals' lines are in the outputs now.
        remove_journals(o.dir,
                        shards ? "shard-" + std::to_string(shard) + "-of-" + std::to_string(shards)
                               : std::string());
        std::size_t ok = 0, diverged = 0, failed = 0;
        for (const Record& r : records)
          (r.status == campaign::RunStatus::ok         ? ok
           : r.status == campaign::RunStatus::diverged ? diverged
                                                       : failed)++;
        std::printf(
            "%s/%s: %zu runs (%zu ok, %zu diverged, %zu failed); %zu run now in %.1f s (%.3g "
            "runs/s)\n",
            o.dir.c_str(),
            shards ? campaign::shard_file(shard, shards).c_str() : campaign::kRunsFile,
            records.size(), ok, diverged, failed, pending.size(), seconds,
            seconds > 0 ? static_cast<double>(pending.size()) / seconds : 0.0);
      }
    }
  }
  return world.broadcast(code);
}

int run_merge(const std::string& dir) {
  ResultsHeader header;
  std::vector<Record> records;
  if (auto e = campaign::collect_shards(dir, header, records)) return report(*e);
  if (auto e = campaign::prepare_directory(dir, {kRmsFigure, kNeesFigure})) return report(*e);
  const int code = write_outputs(dir, header, records);
  if (code == kOk)
    std::printf("%s/%s: %zu runs merged\n", dir.c_str(), campaign::kRunsFile, records.size());
  return code;
}

}  // namespace

void add_campaign(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<CampaignOptions>();
  CLI::App* cmd = app.add_subcommand("campaign",
                                     "Run a Monte Carlo campaign: a scenario's grid of parameters "
                                     "times its seeds (docs/campaign.md)");
  cmd->add_option("CAMPAIGN", o->file, "Campaign file (TOML)");
  cmd->add_option("-o,--output", o->dir,
                  "Campaign directory: runs.csv, summary.json, summary.csv, figures");
  cmd->add_option("-j,--jobs", o->jobs,
                  "Runs at a time (default: the machine's cores; 1 per MPI rank)")
      ->check(positive());
  cmd->add_option(
      "--shard", o->shard,
      "Run only shard K of N (K/N) into DIR/shard-K-of-N.csv; default from SLURM_ARRAY_TASK_*");
  CLI::App* merge = cmd->add_subcommand("merge", "Write a campaign's outputs from its shard files");
  merge->add_option("DIR", o->merge_dir, "Campaign directory holding shard-K-of-N.csv")->required();
  merge->callback([o, &exit_code] { exit_code = run_merge(o->merge_dir); });
  cmd->callback([o, cmd, merge, &exit_code] {
    if (merge->parsed()) return;
    if (o->file.empty() || o->dir.empty()) {
      print_error(
          "campaign: a campaign file and -o DIR are required (or: spinroll campaign merge DIR)\n" +
          cmd->help());
      exit_code = kUsage;
      return;
    }
    // A campaign writes a directory of files: `-` is no standard output here (as for report).
    if (o->dir == "-") {
      print_error("campaign: -o - : a campaign writes a directory, not to standard output");
      exit_code = kUsage;
      return;
    }
    exit_code = run_campaign(*o);
  });
}

}  // namespace spinroll::cli
