#include "spinroll/estimation/smoother.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <functional>
#include <type_traits>
#include <vector>

#include "spinroll/core/angle.hpp"

namespace spinroll {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

io::Error scratch_error(const std::string& dir, const std::string& what, int err) {
  io::Error e;
  e.kind = io::Error::Kind::io;
  e.file = dir;
  e.message = what + ": " + std::strerror(err);
  return e;
}

/// A file without a name in a directory, read and written by offset; it is gone when
/// closed, or when the process ends in any way.
class ScratchFile {
 public:
  ScratchFile() = default;
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  ~ScratchFile() {
    if (fd_ >= 0) ::close(fd_);
  }

  std::optional<io::Error> create(const std::string& dir) {
    dir_ = dir.empty() ? std::string(".") : dir;
    fd_ = ::open(dir_.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
    if (fd_ >= 0) return std::nullopt;
    // A file system without unnamed files: a named one, removed at once.
    std::string templ = dir_ + "/.spinroll-smooth.XXXXXX";
    std::vector<char> name(templ.begin(), templ.end());
    name.push_back('\0');
    fd_ = ::mkostemp(name.data(), O_CLOEXEC);
    if (fd_ < 0) return scratch_error(dir_, "cannot create the smoother's scratch file", errno);
    ::unlink(name.data());
    return std::nullopt;
  }

  std::optional<io::Error> append(const void* data, std::size_t n) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(size_));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) return scratch_error(dir_, "cannot write the smoother's scratch file", errno);
      p += w;
      n -= static_cast<std::size_t>(w);
      size_ += static_cast<std::uint64_t>(w);
    }
    return std::nullopt;
  }

  /// Overwrites what is there (or extends the file).
  std::optional<io::Error> write_at(const void* data, std::size_t n, std::uint64_t offset) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(offset));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) return scratch_error(dir_, "cannot write the smoother's scratch file", errno);
      p += w;
      n -= static_cast<std::size_t>(w);
      offset += static_cast<std::uint64_t>(w);
      size_ = std::max(size_, offset);
    }
    return std::nullopt;
  }

  std::optional<io::Error> read_at(void* data, std::size_t n, std::uint64_t offset) const {
    char* p = static_cast<char*>(data);
    while (n > 0) {
      const ssize_t r = ::pread(fd_, p, n, static_cast<off_t>(offset));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return scratch_error(dir_, "cannot read the smoother's scratch file", errno);
      if (r == 0) return scratch_error(dir_, "the smoother's scratch file is short", EIO);
      p += r;
      n -= static_cast<std::size_t>(r);
      offset += static_cast<std::uint64_t>(r);
    }
    return std::nullopt;
  }

  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }

 private:
  std::string dir_;
  int fd_{-1};
  std::uint64_t size_{0};
};

// Covariances are stored as their upper triangles: 00 01 02 11 12 22.
void store(const Mat3& P, double* out) noexcept {
  out[0] = P(0, 0);
  out[1] = P(0, 1);
  out[2] = P(0, 2);
  out[3] = P(1, 1);
  out[4] = P(1, 2);
  out[5] = P(2, 2);
}
Mat3 load(const double* in) noexcept {
  Mat3 P;
  P << in[0], in[1], in[2], in[1], in[3], in[4], in[2], in[4], in[5];
  return P;
}

enum StepFlags : std::uint8_t {
  kBreak = 1,    ///< the state has no link to the step before (a restart)
  kOutput = 2,   ///< the state after this step is a gyro row's estimate
  kRetimed = 4,  ///< the row's instant was rebuilt from arrival stamps
};

/// One step of the forward filter: a transition of the error state (F, with the
/// predicted covariance and nominal after it), then the updates until the next step (the
/// covariance and nominal after them, and what the updates moved the nominal by). The
/// error state is s_true - s_nominal with s = (-roll, k, b), as the filter feeds it back.
struct StepRecord {
  double F[9];          ///< row-major
  double P_pred[6];     ///< covariance after the transition
  double dx[3];         ///< s_updated - s_predicted: the updates fed back
  double P_upd[6];      ///< covariance after the updates
  double roll_wrapped;  ///< updated nominal: roll as revolutions + wrapped part ...
  double scale_error;   ///< ... scale-factor error and bias
  double bias_rad_s;
  double gyro_rad_s;  ///< the raw rate integrated last (the gyro, or the held rate)
  double t_s;
  std::int64_t roll_revolutions;
  std::array<char, 31> t_text;
  std::uint8_t t_text_size;
  std::uint8_t sources;
  std::uint8_t flags;
};
static_assert(std::is_trivially_copyable_v<StepRecord>);

/// A smoothed gyro row, as the backward pass leaves it (in reverse order).
struct SmoothedRow {
  double t_s;
  double roll_rad;
  double roll_unwrapped_rad;
  double rate_rad_s;
  double bias_rad_s;
  double scale_error;
  double roll_sigma_rad;
  double bias_sigma_rad_s;
  double scale_error_sigma;
  std::array<char, 31> t_text;
  std::uint8_t t_text_size;
  std::uint8_t sources;
  bool retimed;
};
static_assert(std::is_trivially_copyable_v<SmoothedRow>);

// The forward pass's share of the progress shown.
constexpr double kForwardShare = 0.6;

/// The nominal state and covariance of the filter at one moment.
struct Snapshot {
  std::int64_t revolutions{0};
  double wrapped{0};
  double scale_error{0};
  double bias_rad_s{0};
  Mat3 P{Mat3::Zero()};

  void take(const RollFilter<double>& f) noexcept {
    revolutions = f.roll_angle().revolutions();
    wrapped = f.roll_angle().wrapped();
    scale_error = f.errors().scale_error;
    bias_rad_s = f.errors().bias_rad_s;
    P = f.covariance();
  }
  /// s(this) - s(before), s = (-roll, k, b): the roll's difference from its revolutions
  /// and wrapped parts, exact however long the run.
  [[nodiscard]] Vec3 minus(const Snapshot& before) const noexcept {
    const double roll = static_cast<double>(revolutions - before.revolutions) * kTwoPi<double> +
                        (wrapped - before.wrapped);
    return {-roll, scale_error - before.scale_error, bias_rad_s - before.bias_rad_s};
  }
};

/// Records the forward pass: observes every change of the filter's state, and takes the
/// estimator's rows (the gyro rows) as the moments whose smoothed state is wanted. Steps
/// go to the scratch file in blocks.
class Recorder final : public EstimateSink, public RollFilterObserver<double> {
 public:
  Recorder(ScratchFile& file, EstimateSink& user, std::size_t block_steps)
      : file_(file), user_(user), block_steps_(std::max<std::size_t>(block_steps, 1)) {
    block_.reserve(block_steps_);
  }

  // --- the estimator's rows
  void begin(const std::vector<std::string>& unknown) override { user_.begin(unknown); }
  void progress(std::uint64_t rows, double fraction) override {
    user_.progress(rows, fraction >= 0.0 ? kForwardShare * fraction : fraction);
  }
  RollFilterObserver<double>* filter_observer() override { return this; }
  [[nodiscard]] bool stopped() const override { return user_.stopped(); }
  void row(const EstimateRow& r) override {
    if (!open_) start(Mat3::Identity(), !any_);
    if (filter_ != nullptr) last_.take(*filter_);
    cur_.flags |= kOutput;
    if (r.retimed) cur_.flags |= kRetimed;
    cur_.t_s = r.t_s;
    cur_.t_text = r.t_text;
    cur_.t_text_size = r.t_text_size;
    cur_.sources = r.sources;
    cur_.gyro_rad_s = filter_ != nullptr ? filter_->last_gyro() : 0.0;
    close();
    composing_ = false;
  }

  // --- the filter's steps
  void transition(const RollFilter<double>& f, const Mat3& F) override {
    filter_ = &f;
    if (open_ && composing_) {
      // Transitions with no update between them are one step: their product.
      F_ = F * F_;
    } else {
      if (open_) close();
      start(F, !any_);
    }
    last_.take(f);
    pred_ = last_;
    composing_ = true;
  }
  void updated(const RollFilter<double>& f) override {
    filter_ = &f;
    // An update after a gyro row's estimate, with no transition since: a step with F = I.
    if (!open_) start(Mat3::Identity(), !any_);
    composing_ = false;
    last_.take(f);
  }
  void restarted(const RollFilter<double>& f) override {
    filter_ = &f;
    if (open_) close();
    start(Mat3::Identity(), true);
    last_.take(f);
    pred_ = last_;
    composing_ = true;
  }

  /// Ends the last step and writes what is held.
  std::optional<io::Error> finish() {
    if (open_) close();
    flush();
    return error_;
  }
  [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
  [[nodiscard]] std::uint64_t breaks() const noexcept { return breaks_; }

 private:
  void start(const Mat3& F, bool is_break) {
    open_ = true;
    any_ = true;
    F_ = F;
    pred_ = last_;
    cur_ = StepRecord{};
    cur_.flags = is_break ? std::uint8_t{kBreak} : std::uint8_t{0};
  }
  /// The step ends with the state last seen.
  void close() {
    open_ = false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) cur_.F[3 * i + j] = F_(i, j);
    store(pred_.P, cur_.P_pred);
    const Vec3 dx = last_.minus(pred_);
    for (int i = 0; i < 3; ++i) cur_.dx[i] = dx(i);
    store(last_.P, cur_.P_upd);
    cur_.roll_revolutions = last_.revolutions;
    cur_.roll_wrapped = last_.wrapped;
    cur_.scale_error = last_.scale_error;
    cur_.bias_rad_s = last_.bias_rad_s;
    if (cur_.flags & kBreak) ++breaks_;
    ++steps_;
    block_.push_back(cur_);
    if (block_.size() == block_steps_) flush();
  }
  void flush() {
    if (!error_ && !block_.empty())
      error_ = file_.append(block_.data(), block_.size() * sizeof(StepRecord));
    block_.clear();
  }

  ScratchFile& file_;
  EstimateSink& user_;
  std::size_t block_steps_;
  std::vector<StepRecord> block_;
  std::optional<io::Error> error_;
  const RollFilter<double>* filter_{nullptr};
  StepRecord cur_{};
  Mat3 F_{Mat3::Identity()};
  Snapshot pred_, last_;
  bool open_{false};       ///< a step is being recorded
  bool composing_{false};  ///< ... and nothing but transitions happened in it so far
  bool any_{false};        ///< a step was started at all
  std::uint64_t steps_{0}, breaks_{0};
};

/// The backward pass over the recorded steps, last to first (docs/filter.md):
///   C_j = P_j|j F_j+1^T P_j+1|j^-1
///   e_j = C_j (e_j+1 + dx_j+1)            (the smoothed error about the forward nominal)
///   P_j = P_j|j + C_j (P_j+1 - P_j+1|j) C_j^T
/// with e = 0 and P = P_j|j at the last step and before a break.
class Backward {
 public:
  /// The smoothed row of step `r`, when it has one.
  bool step(const StepRecord& r, SmoothedRow& out, SmoothSummary& summary) {
    const Mat3 P_upd = load(r.P_upd);
    Vec3 e = Vec3::Zero();
    Mat3 P = P_upd;
    if (have_next_ && !(next_flags_ & kBreak)) {
      const Eigen::LLT<Mat3> llt(next_P_pred_);
      if (llt.info() == Eigen::Success) {
        // C^T = P_pred^-1 (F P_upd): solved, not inverted.
        const Mat3 CT = llt.solve(next_F_ * P_upd);
        const Mat3 C = CT.transpose();
        e = C * (next_e_ + next_dx_);
        P = P_upd + C * (next_P_ - next_P_pred_) * C.transpose();
        P = 0.5 * (P + P.transpose()).eval();
        if (!e.allFinite() || !P.allFinite()) {
          e.setZero();
          P = P_upd;
          ++summary.singular;
        }
      } else {
        ++summary.singular;
      }
    }
    have_next_ = true;
    next_flags_ = r.flags;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) next_F_(i, j) = r.F[3 * i + j];
    next_P_pred_ = load(r.P_pred);
    next_dx_ = Vec3(r.dx[0], r.dx[1], r.dx[2]);
    next_e_ = e;
    next_P_ = P;
    if (!(r.flags & kOutput)) return false;

    // s = (-roll, k, b): the true roll is the nominal's less e(0).
    const double wrapped = r.roll_wrapped - e(0);
    out.t_s = r.t_s;
    out.t_text = r.t_text;
    out.t_text_size = r.t_text_size;
    out.sources = r.sources;
    out.retimed = (r.flags & kRetimed) != 0;
    out.roll_rad = wrap_pi(wrapped);
    out.roll_unwrapped_rad = static_cast<double>(r.roll_revolutions) * kTwoPi<double> + wrapped;
    out.scale_error = r.scale_error + e(1);
    out.bias_rad_s = r.bias_rad_s + e(2);
    const GyroErrors<double> errors{out.scale_error, out.bias_rad_s};
    out.rate_rad_s = correct_rate(r.gyro_rad_s, errors);
    out.roll_sigma_rad = std::sqrt(std::max(0.0, P(0, 0)));
    out.scale_error_sigma = std::sqrt(std::max(0.0, P(1, 1)));
    out.bias_sigma_rad_s = std::sqrt(std::max(0.0, P(2, 2)));
    if (P_upd(0, 0) > 0.0)
      summary.max_sigma_ratio =
          std::max(summary.max_sigma_ratio, out.roll_sigma_rad / std::sqrt(P_upd(0, 0)));
    return true;
  }

 private:
  bool have_next_{false};
  std::uint8_t next_flags_{0};
  Mat3 next_F_{Mat3::Identity()};
  Mat3 next_P_pred_{Mat3::Identity()};
  Vec3 next_dx_{Vec3::Zero()};
  Vec3 next_e_{Vec3::Zero()};
  Mat3 next_P_{Mat3::Zero()};
};

std::optional<io::Error> smooth(
    const std::function<std::optional<io::Error>(EstimateSink&)>& forward,
    const EstimatorSettings& settings, const SmoothOptions& options, EstimateSink& sink,
    const EstimateSummary& forward_summary, SmoothSummary* smooth_summary) {
  SmoothSummary summary;
  if (settings.mode != EstimatorMode::filter) {
    io::Error e;
    e.kind = io::Error::Kind::io;
    e.message = "only the filter is smoothed (not a baseline)";
    return e;
  }
  ScratchFile steps;
  if (auto e = steps.create(options.scratch_dir)) return e;
  const std::size_t block = std::max<std::size_t>(options.block_steps, 1);
  std::uint64_t n = 0;
  {
    Recorder recorder(steps, sink, block);
    if (auto e = forward(recorder)) return e;
    if (sink.stopped()) return std::nullopt;  // the caller stopped the run: nothing to smooth
    if (auto e = recorder.finish()) return e;
    n = recorder.steps();
    summary.steps = n;
    summary.breaks = recorder.breaks();
  }

  // Backward, block by block from the end. A block's smoothed rows (fewer than its steps,
  // and smaller) take the place of its steps in the file, which the pass is done with:
  // their count, then the rows in input order.
  std::vector<StepRecord> records(std::min<std::uint64_t>(n, block));
  std::vector<SmoothedRow> rows;
  rows.reserve(records.size());
  Backward backward;
  const auto block_start = [&](std::uint64_t k) {  // the k-th block from the end: [lo, hi)
    return n > (k + 1) * block ? n - (k + 1) * block : 0;
  };
  const std::uint64_t blocks = (n + block - 1) / block;
  for (std::uint64_t k = 0; k < blocks; ++k) {
    if (sink.stopped()) return std::nullopt;
    const std::uint64_t hi = n - k * block;
    const std::uint64_t lo = block_start(k);
    const auto count = static_cast<std::size_t>(hi - lo);
    const std::uint64_t at = lo * sizeof(StepRecord);
    if (auto e = steps.read_at(records.data(), count * sizeof(StepRecord), at)) return e;
    rows.clear();
    SmoothedRow out{};
    for (std::size_t i = count; i-- > 0;)
      if (backward.step(records[i], out, summary)) rows.push_back(out);
    std::reverse(rows.begin(), rows.end());
    const std::uint64_t m = rows.size();
    static_assert(sizeof(std::uint64_t) + sizeof(SmoothedRow) <= sizeof(StepRecord));
    if (auto e = steps.write_at(&m, sizeof m, at)) return e;
    if (auto e = steps.write_at(rows.data(), rows.size() * sizeof(SmoothedRow), at + sizeof m))
      return e;
    sink.progress(n - lo, kForwardShare + (1.0 - kForwardShare) * 0.8 *
                                              static_cast<double>(n - lo) / static_cast<double>(n));
  }
  summary.scratch_bytes = steps.size();
  records = {};

  // The smoothed rows in input order: the blocks from the first. The state is of the
  // gyro's delay before each row's stamp; the row's roll is brought to the stamp by the
  // rate, as the forward filter's is.
  const double gyro_delay_s = forward_summary.tuning.gyro_delay_s;
  EstimateRow est;
  for (std::uint64_t k = blocks; k-- > 0;) {
    if (sink.stopped()) return std::nullopt;
    const std::uint64_t at = block_start(k) * sizeof(StepRecord);
    std::uint64_t m = 0;
    if (auto e = steps.read_at(&m, sizeof m, at)) return e;
    rows.resize(static_cast<std::size_t>(m));
    if (auto e = steps.read_at(rows.data(), rows.size() * sizeof(SmoothedRow), at + sizeof m))
      return e;
    for (const SmoothedRow& r : rows) {
      est.t_s = r.t_s;
      est.retimed = r.retimed;
      est.t_text = r.t_text;
      est.t_text_size = r.t_text_size;
      est.roll_rad =
          gyro_delay_s == 0.0 ? r.roll_rad : wrap_pi(r.roll_rad + r.rate_rad_s * gyro_delay_s);
      est.roll_unwrapped_rad = r.roll_unwrapped_rad + r.rate_rad_s * gyro_delay_s;
      est.rate_rad_s = r.rate_rad_s;
      est.gyro_bias_rad_s = r.bias_rad_s;
      est.gyro_scale_error = r.scale_error;
      est.roll_sigma_rad = r.roll_sigma_rad;
      est.gyro_bias_sigma_rad_s = r.bias_sigma_rad_s;
      est.gyro_scale_error_sigma = r.scale_error_sigma;
      est.sources = r.sources;
      sink.row(est);
    }
    const double emitted = static_cast<double>(blocks - k) / static_cast<double>(blocks);
    sink.progress(n + (blocks - k) * block,
                  kForwardShare + (1.0 - kForwardShare) * (0.8 + 0.2 * emitted));
  }
  if (smooth_summary != nullptr) *smooth_summary = summary;
  return std::nullopt;
}

}  // namespace

std::optional<io::Error> smooth_rows(RowSource& source, const EstimatorSettings& settings,
                                     const SmoothOptions& options, EstimateSink& sink,
                                     EstimateSummary& summary, SmoothSummary* smooth_summary) {
  return smooth(
      [&](EstimateSink& recorder) { return estimate_rows(source, settings, recorder, summary); },
      settings, options, sink, summary, smooth_summary);
}

std::optional<io::Error> smooth_log(const std::string& path, const EstimatorSettings& settings,
                                    const SmoothOptions& options, EstimateSink& sink,
                                    EstimateSummary& summary, SmoothSummary* smooth_summary) {
  return smooth(
      [&](EstimateSink& recorder) { return estimate_log(path, settings, recorder, summary); },
      settings, options, sink, summary, smooth_summary);
}

}  // namespace spinroll
