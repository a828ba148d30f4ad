#include "ahrs/calibration/gyro.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "ahrs/core/error.hpp"

namespace ahrs::calibration {

GyroBiasResult gyro_bias(std::span<const Eigen::Vector3d> rate) {
  GyroBiasResult r;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& w : rate)
    if (w.allFinite()) {
      s += w;
      ++r.used;
    }
  if (r.used < 2)
    throw Error("gyro bias needs at least 2 finite samples, got " + std::to_string(r.used));
  const double n = static_cast<double>(r.used);
  r.bias = s / n;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (const auto& w : rate)
    if (w.allFinite()) ss += (w - r.bias).cwiseAbs2();
  r.std = (ss / (n - 1.0)).cwiseSqrt();
  r.standard_error = r.std / std::sqrt(n);
  return r;
}

GyroScaleResult gyro_turns(std::span<const Eigen::Vector3d> rate, const Eigen::Vector3d& bias,
                           const std::vector<bool>& saturated, const GyroScaleOptions& opts) {
  const std::size_t n = rate.size();
  if (n < 3) throw Error("gyro scale: too few samples (" + std::to_string(n) + ")");
  if (!(opts.rate_hz > 0.0)) throw Error("gyro scale: the sample rate must be positive");
  const double dt = 1.0 / opts.rate_hz;
  GyroScaleResult r;
  // Turned axis: the largest integrated |w - bias|.
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (const auto& w : rate)
    if (w.allFinite()) total += (w - bias).cwiseAbs();
  if (opts.axis >= 0 && opts.axis < 3) {
    r.axis = opts.axis;
  } else {
    Eigen::Index a = 0;
    total.maxCoeff(&a);
    r.axis = static_cast<int>(a);
  }
  // angle_k = sum_{j<=k} (w_j - bias) dt; non-finite samples count as zero rate.
  std::vector<double> w(n), angle(n);
  double peak = 0.0, acc = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    w[k] = std::isfinite(rate[k][r.axis]) ? rate[k][r.axis] - bias[r.axis] : 0.0;
    peak = std::max(peak, std::abs(w[k]));
    acc += w[k] * dt;
    angle[k] = acc;
  }
  const double thr = opts.rest_threshold > 0.0 ? opts.rest_threshold : 0.15 * peak;
  const auto min_rest =
      static_cast<std::size_t>(std::max(1.0, std::round(opts.rest_s * opts.rate_hz)));
  // Rest runs and their plateau angle.
  struct Rest {
    std::size_t begin, end;
    double level;
  };
  std::vector<Rest> rests;
  for (std::size_t k = 0; k < n;) {
    if (std::abs(w[k]) > thr) {
      ++k;
      continue;
    }
    std::size_t j = k;
    while (j < n && std::abs(w[j]) <= thr) ++j;
    if (j - k >= min_rest) {
      double s = 0.0;
      for (std::size_t i = k; i < j; ++i) s += angle[i];
      rests.push_back({k, j, s / static_cast<double>(j - k)});
    }
    k = j;
  }
  // A small step between two plateaus is a correction or a pause within a turn (a hand that
  // stops at -14 deg on its way back from -91 deg to the table), not a turn: drop the shorter of
  // its two plateaus, which merges it into its neighbour, and repeat (smallest step first).
  // Only dropping the small step would count the partial -91 -> -14 as a whole turn.
  auto step = [&](std::size_t i) { return std::abs(rests[i].level - rests[i - 1].level); };
  for (std::size_t guard = rests.size(); guard > 0 && rests.size() > 2; --guard) {
    double biggest = 0.0, smallest = 0.0;
    std::size_t at = 0;
    for (std::size_t i = 1; i < rests.size(); ++i) {
      biggest = std::max(biggest, step(i));
      if (at == 0 || step(i) < smallest) {
        smallest = step(i);
        at = i;
      }
    }
    if (!(smallest < opts.min_turn_fraction * biggest)) break;
    const std::size_t len_before = rests[at - 1].end - rests[at - 1].begin;
    const std::size_t len_after = rests[at].end - rests[at].begin;
    rests.erase(rests.begin() + static_cast<std::ptrdiff_t>(len_after < len_before ? at : at - 1));
  }
  double biggest = 0.0;
  for (std::size_t i = 1; i < rests.size(); ++i) biggest = std::max(biggest, step(i));
  for (std::size_t i = 1; i < rests.size(); ++i) {
    GyroTurn t;
    t.begin = rests[i - 1].end;
    t.end = rests[i].begin;
    t.angle = rests[i].level - rests[i - 1].level;
    for (std::size_t k = t.begin; k < t.end && k < saturated.size(); ++k)
      t.saturated = t.saturated || saturated[k];
    if (biggest > 0.0 && std::abs(t.angle) >= opts.min_turn_fraction * biggest)
      r.turns.push_back(t);
  }
  double s = 0.0, s2 = 0.0;
  for (const auto& t : r.turns) {
    if (t.saturated) continue;
    s += std::abs(t.angle);
    s2 += t.angle * t.angle;
    ++r.used_turns;
  }
  if (r.used_turns == 0)
    throw Error(std::string("gyro scale: no unsaturated turn about ") + "xyz"[r.axis] +
                " found between rests (pause still for at least " + std::to_string(opts.rest_s) +
                " s between turns)");
  const double m = static_cast<double>(r.used_turns);
  r.mean_abs_angle = s / m;
  r.std_abs_angle =
      r.used_turns > 1
          ? std::sqrt(std::max(0.0, (s2 - m * r.mean_abs_angle * r.mean_abs_angle) / (m - 1.0)))
          : 0.0;
  return r;
}

}  // namespace ahrs::calibration
