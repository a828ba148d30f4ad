#include "ahrs/calibration/six_position.hpp"

#include "ahrs/core/error.hpp"

namespace ahrs::calibration {
namespace {

int pose_of(const Eigen::Vector3d& m) {
  Eigen::Index axis = 0;
  m.cwiseAbs().maxCoeff(&axis);
  return static_cast<int>(axis) * 2 + (m[axis] >= 0.0 ? 0 : 1);
}

const char* pose_name(int p) {
  static const char* names[6] = {"+x up",          "-x up (x down)", "+y up",
                                 "-y up (y down)", "+z up",          "-z up (z down)"};
  return names[p];
}

}  // namespace

SixPositionResult six_position_from_means(std::span<const Eigen::Vector3d> means,
                                          std::span<const std::size_t> counts, double gravity) {
  SixPositionResult r;
  r.gravity = gravity;
  std::array<bool, 6> have{};
  for (std::size_t i = 0; i < means.size(); ++i) {
    if (!means[i].allFinite())
      throw Error("six-position: pose " + std::to_string(i + 1) + " has a non-finite mean");
    const int p = pose_of(means[i]);
    const std::size_t c = i < counts.size() ? counts[i] : 1;
    if (have[p] && r.pose_samples[p] >= c) continue;  // keep the longest of a pose
    have[p] = true;
    r.pose_mean[p] = means[i];
    r.pose_samples[p] = c;
  }
  std::string missing;
  for (int p = 0; p < 6; ++p)
    if (!have[p]) missing += (missing.empty() ? "" : ", ") + std::string(pose_name(p));
  if (!missing.empty())
    throw Error("six-position: no static pose with " + missing +
                " (need each axis once up and once down)");
  for (int axis = 0; axis < 3; ++axis) {
    const double up = r.pose_mean[2 * axis][axis], down = r.pose_mean[2 * axis + 1][axis];
    r.cal.b[axis] = (up + down) / 2.0;
    r.cal.A(axis, axis) = 2.0 * gravity / (up - down);
  }
  return r;
}

SixPositionResult six_position_from_log(std::span<const Eigen::Vector3d> accel,
                                        const StaticDetectOptions& opts, double gravity) {
  const auto segs = find_static_segments(accel, opts);
  std::vector<Eigen::Vector3d> means;
  std::vector<std::size_t> counts;
  for (const auto& s : segs) {
    means.push_back(s.mean);
    counts.push_back(s.end - s.begin);
  }
  if (segs.size() < 6)
    throw Error("six-position: found " + std::to_string(segs.size()) +
                " static segments, need six poses (hold each still for at least " +
                std::to_string(opts.min_duration_s) + " s)");
  return six_position_from_means(means, counts, gravity);
}

}  // namespace ahrs::calibration
