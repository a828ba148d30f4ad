#pragma once
// Rest / motion detection on a recording, for excluding moving accelerometer samples from an
// ellipsoid fit and for finding the static poses of a six-position calibration.
//   moving_k = max over the window centred on k of | |a_j| - mean |a| | > threshold
// i.e. the norm of the specific force must stay flat: a rotation at rest keeps |a| = g, linear
// acceleration and shaking do not.
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace ahrs::calibration {

struct MotionDetectOptions {
  double rate_hz = 50.0;    // sample rate of the recording [Hz]
  double window_s = 0.2;    // length of the centred window [s]; raising it marks more
                            // samples around each disturbance as moving
  double threshold = 0.05;  // allowed deviation of |a| inside the window, as a fraction of
                            // the median |a| (0.05 = 5 %); raising it keeps more samples
};

// true = moving. Samples with non-finite values are marked moving.
std::vector<bool> detect_motion(std::span<const Eigen::Vector3d> accel,
                                const MotionDetectOptions& opts);

struct StaticSegment {
  std::size_t begin = 0, end = 0;  // [begin, end) sample indices
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d std = Eigen::Vector3d::Zero();
};

struct StaticDetectOptions {
  double rate_hz = 50.0;        // [Hz]
  double window_s = 0.5;        // window for the per-axis standard deviation [s]
  double max_std = 0.02;        // per-axis std inside the window, fraction of the median |x|;
                                // raising it accepts shakier poses
  double min_duration_s = 1.0;  // shortest static segment kept [s]
};

// Static segments: runs where every axis' windowed standard deviation stays below max_std.
std::vector<StaticSegment> find_static_segments(std::span<const Eigen::Vector3d> x,
                                                const StaticDetectOptions& opts);

}  // namespace ahrs::calibration
