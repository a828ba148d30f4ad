#include "ahrs/calibration/minmax.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ahrs/core/error.hpp"

namespace ahrs::calibration {

MinMaxResult fit_minmax(std::span<const Eigen::Vector3d> points, const MinMaxOptions& opts) {
  std::vector<Eigen::Vector3d> x;
  for (const auto& p : points)
    if (p.allFinite()) x.push_back(p);
  if (x.size() < 20)
    throw Error("min/max calibration needs at least 20 finite points, got " +
                std::to_string(x.size()));
  MinMaxResult r;
  r.used = x.size();
  const std::size_t n = x.size();
  const auto trim = static_cast<std::size_t>(std::floor(opts.trim_fraction * n));
  const std::size_t avg =
      std::max<std::size_t>(5, static_cast<std::size_t>(std::round(opts.average_fraction * n)));
  if (2 * (trim + avg) > n) throw Error("min/max calibration: too few points for the averaging");
  std::vector<double> v(n);
  double half_prod = 1.0;
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < n; ++i) v[i] = x[i][axis];
    std::sort(v.begin(), v.end());
    double lo = 0.0, hi = 0.0;
    for (std::size_t i = 0; i < avg; ++i) {
      lo += v[trim + i];
      hi += v[n - 1 - trim - i];
    }
    r.lo[axis] = lo / static_cast<double>(avg);
    r.hi[axis] = hi / static_cast<double>(avg);
    const double half = (r.hi[axis] - r.lo[axis]) / 2.0;
    if (!(half > 0.0))
      throw Error(std::string("min/max calibration: axis ") + "xyz"[axis] +
                  " has no range (the sensor was not turned about it)");
    half_prod *= half;
  }
  r.field_radius = opts.field_radius > 0.0 ? opts.field_radius : std::cbrt(half_prod);
  r.cal.b = (r.hi + r.lo) / 2.0;
  r.cal.A = (2.0 * r.field_radius * (r.hi - r.lo).cwiseInverse()).asDiagonal();
  return r;
}

}  // namespace ahrs::calibration
