#include "ahrs/calibration/static_detect.hpp"

#include <algorithm>
#include <cmath>

namespace ahrs::calibration {
namespace {

double median_norm(std::span<const Eigen::Vector3d> x) {
  std::vector<double> n;
  n.reserve(x.size());
  for (const auto& v : x)
    if (v.allFinite()) n.push_back(v.norm());
  if (n.empty()) return 0.0;
  auto mid = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
  std::nth_element(n.begin(), mid, n.end());
  return *mid;
}

std::size_t half_window(double rate_hz, double window_s) {
  const double w = std::max(0.0, rate_hz * window_s);
  return static_cast<std::size_t>(std::max(1.0, std::round(w / 2.0)));
}

}  // namespace

std::vector<bool> detect_motion(std::span<const Eigen::Vector3d> accel,
                                const MotionDetectOptions& opts) {
  const std::size_t n = accel.size();
  std::vector<bool> moving(n, false);
  const double g = median_norm(accel);
  const double tol = opts.threshold * g;
  const std::size_t h = half_window(opts.rate_hz, opts.window_s);
  std::vector<double> norm(n);
  for (std::size_t i = 0; i < n; ++i)
    norm[i] = accel[i].allFinite() ? accel[i].norm() : std::nan("");
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= h ? i - h : 0, hi = std::min(n, i + h + 1);
    double s = 0.0;
    bool finite = true;
    for (std::size_t j = lo; j < hi; ++j) {
      finite = finite && std::isfinite(norm[j]);
      s += norm[j];
    }
    if (!finite) {
      moving[i] = true;
      continue;
    }
    const double mean = s / static_cast<double>(hi - lo);
    double dev = 0.0;
    for (std::size_t j = lo; j < hi; ++j) dev = std::max(dev, std::abs(norm[j] - mean));
    moving[i] = dev > tol;
  }
  return moving;
}

std::vector<StaticSegment> find_static_segments(std::span<const Eigen::Vector3d> x,
                                                const StaticDetectOptions& opts) {
  const std::size_t n = x.size();
  const double scale = median_norm(x);
  const double tol = opts.max_std * (scale > 0.0 ? scale : 1.0);
  const std::size_t h = half_window(opts.rate_hz, opts.window_s);
  std::vector<bool> rest(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= h ? i - h : 0, hi = std::min(n, i + h + 1);
    Eigen::Vector3d s = Eigen::Vector3d::Zero(), s2 = Eigen::Vector3d::Zero();
    bool finite = true;
    for (std::size_t j = lo; j < hi; ++j) {
      finite = finite && x[j].allFinite();
      s += x[j];
      s2 += x[j].cwiseAbs2();
    }
    if (!finite) continue;
    const double m = static_cast<double>(hi - lo);
    const Eigen::Vector3d var = (s2 / m - (s / m).cwiseAbs2()).cwiseMax(0.0);
    rest[i] = var.cwiseSqrt().maxCoeff() <= tol;
  }
  std::vector<StaticSegment> segs;
  const auto min_len =
      static_cast<std::size_t>(std::max(1.0, std::round(opts.min_duration_s * opts.rate_hz)));
  for (std::size_t i = 0; i < n;) {
    if (!rest[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && rest[j]) ++j;
    if (j - i >= min_len) {
      StaticSegment s;
      s.begin = i;
      s.end = j;
      Eigen::Vector3d s2 = Eigen::Vector3d::Zero();
      for (std::size_t k = i; k < j; ++k) {
        s.mean += x[k];
        s2 += x[k].cwiseAbs2();
      }
      const double m = static_cast<double>(j - i);
      s.mean /= m;
      s.std = (s2 / m - s.mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
      segs.push_back(s);
    }
    i = j;
  }
  return segs;
}

}  // namespace ahrs::calibration
