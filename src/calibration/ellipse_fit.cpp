#include "spinroll/calibration/ellipse_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace spinroll {

const char* to_string(FitFailure f) noexcept {
  switch (f) {
    case FitFailure::too_few_samples:
      return "too few samples";
    case FitFailure::degenerate:
      return "degenerate: the points lie on a line or at a point";
    case FitFailure::not_an_ellipse:
      return "the points do not trace an ellipse";
  }
  return "unknown";
}

const char* to_string(MagVerdict v) noexcept {
  switch (v) {
    case MagVerdict::adequate:
      return "adequate";
    case MagVerdict::degraded:
      return "degraded";
    case MagVerdict::not_usable:
      return "not usable";
  }
  return "unknown";
}

double EllipseCalibration::field_strength() const noexcept {
  return std::sqrt(semi_major * semi_minor);
}

void EllipseFitter::set_normalisation(double centre_y, double centre_z, double scale) noexcept {
  cy_ = centre_y;
  cz_ = centre_z;
  scale_ = scale;
  reset();
}

void EllipseFitter::reset() noexcept {
  scatter_.setZero();
  sectors_.fill(0.0);
}

void EllipseFitter::add(double y, double z, double weight) noexcept {
  if (!(scale_ > 0.0) || !std::isfinite(y) || !std::isfinite(z) || !(weight > 0.0)) return;
  const double u = (y - cy_) / scale_;
  const double v = (z - cz_) / scale_;
  Eigen::Matrix<double, 6, 1> d;
  d << u * u, u * v, v * v, u, v, 1.0;
  scatter_.selfadjointView<Eigen::Lower>().rankUpdate(d, weight);
  const double a = std::atan2(v, u);
  auto k = static_cast<int>(std::floor((a + std::numbers::pi) / (2.0 * std::numbers::pi) * 36.0));
  k = std::clamp(k, 0, 35);
  sectors_[static_cast<std::size_t>(k)] += weight;
}

void EllipseFitter::decay(double factor) noexcept {
  scatter_ *= factor;
  for (auto& s : sectors_) s *= factor;
}

double EllipseFitter::coverage() const noexcept {
  // A sector counts when it holds at least a tenth of an even share of the samples.
  const double total = samples();
  if (!(total > 0.0)) return 0.0;
  int covered = 0;
  for (const double s : sectors_) covered += s > 0.1 * total / 36.0 ? 1 : 0;
  return covered / 36.0;
}

EllipseFitter::Result EllipseFitter::fit() const {
  Result r;
  if (!(samples() >= kMinSamples)) return r;
  const Eigen::Matrix<double, 6, 6> S = scatter_.selfadjointView<Eigen::Lower>();
  // Halir & Flusser: split into the quadratic (S1), mixed (S2) and linear (S3) parts.
  const Eigen::Matrix3d S1 = S.topLeftCorner<3, 3>();
  const Eigen::Matrix3d S2 = S.topRightCorner<3, 3>();
  const Eigen::Matrix3d S3 = S.bottomRightCorner<3, 3>();
  const Eigen::FullPivLU<Eigen::Matrix3d> lu3(S3);
  if (!lu3.isInvertible() || lu3.rcond() < 1e-12) {
    r.failure = FitFailure::degenerate;
    return r;
  }
  const Eigen::Matrix3d T = -lu3.solve(S2.transpose());
  const Eigen::Matrix3d M = S1 + S2 * T;
  // Premultiply by the inverse of the constraint matrix C1 = [[0,0,2],[0,-1,0],[2,0,0]].
  Eigen::Matrix3d N;
  N.row(0) = M.row(2) / 2.0;
  N.row(1) = -M.row(1);
  N.row(2) = M.row(0) / 2.0;
  if (!N.allFinite()) {
    r.failure = FitFailure::degenerate;
    return r;
  }
  const Eigen::EigenSolver<Eigen::Matrix3d> es(N);
  int best = -1;
  double best_cond = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(es.eigenvalues()(i).imag()) >
        1e-9 * (1.0 + std::fabs(es.eigenvalues()(i).real())))
      continue;
    const Eigen::Vector3d a = es.eigenvectors().col(i).real();
    const double cond = 4.0 * a(0) * a(2) - a(1) * a(1);  // > 0 for an ellipse
    if (cond > best_cond) {
      best_cond = cond;
      best = i;
    }
  }
  if (best < 0) {
    r.failure = FitFailure::not_an_ellipse;
    return r;
  }
  const Eigen::Vector3d a1 = es.eigenvectors().col(best).real();
  const Eigen::Vector3d a2 = T * a1;
  // Conic A u^2 + B uv + C v^2 + D u + E v + F = 0 in normalised coordinates.
  const double A = a1(0), B = a1(1), C = a1(2), D = a2(0), E = a2(1), F = a2(2);
  Eigen::Matrix2d Q;
  Q << A, B / 2.0, B / 2.0, C;
  const Eigen::Vector2d centre = Q.fullPivLu().solve(Eigen::Vector2d(-D / 2.0, -E / 2.0));
  const double f0 = A * centre(0) * centre(0) + B * centre(0) * centre(1) +
                    C * centre(1) * centre(1) + D * centre(0) + E * centre(1) + F;
  // (u - c)^T Q (u - c) = -f0: the unit-circle form is M = Q / (-f0), positive definite.
  Eigen::Matrix2d Mn = Q / (-f0);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e2(Mn);
  if (!centre.allFinite() || !(e2.eigenvalues().minCoeff() > 0.0)) {
    r.failure = FitFailure::not_an_ellipse;
    return r;
  }
  // Back to raw units: u = (m - c_raw) / scale, so M_raw = Mn / scale^2.
  const Eigen::Vector2d lambda = e2.eigenvalues() / (scale_ * scale_);
  const Eigen::Matrix2d V = e2.eigenvectors();
  const Eigen::Matrix2d W = V * lambda.cwiseSqrt().asDiagonal() * V.transpose();
  EllipseCalibration cal;
  cal.offset = {cy_ + scale_ * centre(0), cz_ + scale_ * centre(1)};
  cal.soft_iron = {W(0, 0), W(0, 1), W(1, 0), W(1, 1)};
  // Eigenvalues ascending: the smallest belongs to the major axis.
  cal.semi_major = 1.0 / std::sqrt(lambda(0));
  cal.semi_minor = 1.0 / std::sqrt(lambda(1));
  cal.tilt_deg = std::atan2(V(1, 0), V(0, 0)) * 180.0 / std::numbers::pi;
  if (cal.tilt_deg > 90.0) cal.tilt_deg -= 180.0;
  if (cal.tilt_deg <= -90.0) cal.tilt_deg += 180.0;
  r.calibration = cal;
  return r;
}

MagAdequacy assess(const EllipseCalibration& cal, double radius_rms, double noise_radius_rms,
                   double coverage, std::optional<double> expected_strength,
                   const AdequacyThresholds& t) {
  MagAdequacy a;
  a.radius_rms = radius_rms;
  a.noise_radius_rms = noise_radius_rms;
  a.coverage = coverage;
  a.axis_ratio = cal.axis_ratio();
  if (expected_strength && *expected_strength > 0.0)
    a.strength_ratio = cal.field_strength() / *expected_strength;
  // Roughness of the calibrated circle beyond what the noise explains.
  const double excess =
      std::sqrt(std::max(0.0, radius_rms * radius_rms - noise_radius_rms * noise_radius_rms));
  const double strength_error = a.strength_ratio ? std::fabs(*a.strength_ratio - 1.0) : 0.0;

  // The score: the product of how far each figure is from its "not usable" limit.
  const auto part = [](double value, double good, double bad) {
    return std::clamp((bad - value) / (bad - good), 0.0, 1.0);
  };
  a.score = part(excess, 0.0, t.max_excess_rms_degraded) *
            part(-coverage, -1.0, -t.min_coverage_degraded) *
            part(a.axis_ratio, 1.0, t.max_axis_ratio_degraded);

  if (excess > t.max_excess_rms_degraded) {
    a.verdict = MagVerdict::not_usable;
    a.reason = "the calibrated picture is far from a circle";
  } else if (coverage < t.min_coverage_degraded) {
    a.verdict = MagVerdict::not_usable;
    a.reason = "the samples cover too little of the circle";
  } else if (a.axis_ratio > t.max_axis_ratio_degraded) {
    a.verdict = MagVerdict::not_usable;
    a.reason = "the ellipse is too elongated";
  } else if (excess > t.max_excess_rms_adequate || coverage < t.min_coverage_adequate ||
             a.axis_ratio > t.max_axis_ratio_adequate || strength_error > t.max_strength_error) {
    a.verdict = MagVerdict::degraded;
    a.reason = excess > t.max_excess_rms_adequate         ? "the calibrated circle is rough"
               : coverage < t.min_coverage_adequate       ? "partial coverage of the circle"
               : a.axis_ratio > t.max_axis_ratio_adequate ? "a strongly elongated ellipse"
                                                          : "field strength unlike the expected";
  } else {
    a.verdict = MagVerdict::adequate;
    a.reason = "a clean circle after calibration";
  }
  return a;
}

}  // namespace spinroll

namespace spinroll {

CalibrationPicture calibrate(const std::vector<std::array<double, 2>>& samples,
                             double noise_radius_rms, std::optional<double> expected_strength,
                             const EllipseCalibration* fixed) {
  CalibrationPicture p;
  p.samples = samples.size();
  if (fixed != nullptr) {
    p.calibration = *fixed;
    // The ellipse a fixed calibration implies: (m - h)^T W^T W (m - h) = 1.
    const Eigen::Matrix2d W =
        Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(fixed->soft_iron.data());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e(W.transpose() * W);
    if (e.eigenvalues().minCoeff() > 0.0) {
      p.calibration->semi_major = 1.0 / std::sqrt(e.eigenvalues()(0));
      p.calibration->semi_minor = 1.0 / std::sqrt(e.eigenvalues()(1));
      const Eigen::Vector2d major = e.eigenvectors().col(0);
      double tilt = std::atan2(major(1), major(0)) * 180.0 / std::numbers::pi;
      if (tilt > 90.0) tilt -= 180.0;
      if (tilt <= -90.0) tilt += 180.0;
      p.calibration->tilt_deg = tilt;
    }
  } else {
    if (samples.size() < static_cast<std::size_t>(EllipseFitter::kMinSamples)) {
      p.failure = FitFailure::too_few_samples;
    } else {
      // Normalise with the samples' mean and RMS distance from it.
      double my = 0, mz = 0;
      for (const auto& s : samples) my += s[0], mz += s[1];
      my /= static_cast<double>(samples.size());
      mz /= static_cast<double>(samples.size());
      double r2 = 0;
      for (const auto& s : samples) r2 += (s[0] - my) * (s[0] - my) + (s[1] - mz) * (s[1] - mz);
      const double scale = std::sqrt(r2 / static_cast<double>(samples.size()));
      if (!(scale > 0.0) || !std::isfinite(scale)) {
        p.failure = FitFailure::degenerate;
      } else {
        EllipseFitter fitter;
        fitter.set_normalisation(my, mz, scale);
        for (const auto& s : samples) fitter.add(s[0], s[1]);
        const auto r = fitter.fit();
        p.calibration = r.calibration;
        if (!r.calibration) p.failure = r.failure;
      }
    }
  }
  if (!p.calibration) {
    p.adequacy.verdict = MagVerdict::not_usable;
    p.adequacy.reason = std::string("no calibration: ") + to_string(*p.failure);
    return p;
  }
  // The picture: roughness of the calibrated circle and the sectors it covers. A fit maps
  // the field to the unit circle; a given calibration ("fixed", or "none" for samples
  // calibrated already) may keep any unit, so the circle's radius is the samples' mean.
  double radius = 1.0;
  if (fixed != nullptr && !samples.empty()) {
    double sum = 0;
    for (const auto& s : samples) {
      const auto m = p.calibration->apply(s[0], s[1]);
      sum += std::hypot(m[0], m[1]);
    }
    radius = sum / static_cast<double>(samples.size());
    if (!(radius > 0.0) || !std::isfinite(radius)) {
      p.adequacy.verdict = MagVerdict::not_usable;
      p.adequacy.reason = "no field: the calibrated samples have no radius";
      return p;
    }
  }
  double sq = 0;
  std::array<std::size_t, 36> sectors{};
  for (const auto& s : samples) {
    const auto m = p.calibration->apply(s[0], s[1]);
    const double r = std::hypot(m[0], m[1]) / radius;
    sq += (r - 1.0) * (r - 1.0);
    auto k = static_cast<int>(
        std::floor((std::atan2(m[1], m[0]) + std::numbers::pi) / (2.0 * std::numbers::pi) * 36.0));
    sectors[static_cast<std::size_t>(std::clamp(k, 0, 35))]++;
  }
  const double n = static_cast<double>(std::max<std::size_t>(samples.size(), 1));
  int covered = 0;
  for (const auto c : sectors) covered += static_cast<double>(c) > 0.1 * n / 36.0 ? 1 : 0;
  p.adequacy = assess(*p.calibration, std::sqrt(sq / n), noise_radius_rms, covered / 36.0,
                      expected_strength);
  return p;
}

}  // namespace spinroll
