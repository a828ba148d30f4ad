#pragma once
// Per-axis min/max calibration of a sensor rotated through many attitudes (the lab's naive
// magnetometer calibration, part 4), with robust extremes instead of single samples:
//   hi_i, lo_i = mean of the `average_fraction` most extreme samples of axis i after dropping
//                the outermost `trim_fraction` as outliers
//   b_i = (hi_i + lo_i) / 2,   A = diag(r / ((hi_i - lo_i) / 2))
#include <span>
#include <string>

#include <Eigen/Core>

#include "ahrs/calibration/sensor_model.hpp"

namespace ahrs::calibration {

struct MinMaxOptions {
  // Radius of the calibrated sphere (sensor units); 0: the geometric mean of the half-ranges.
  double field_radius = 0.0;
  // Fraction of samples dropped at each end of every axis as outliers (spikes); raising it
  // is more robust and biases the extremes inwards.
  double trim_fraction = 0.005;
  // Fraction of samples averaged at each end (at least 5 samples); raising it lowers the
  // noise of the extremes and biases them inwards.
  double average_fraction = 0.01;
};

struct MinMaxResult {
  SensorCalibration cal;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  double field_radius = 0.0;
  std::size_t used = 0;
};

// Throws Error on fewer than 20 finite points or an axis without range.
MinMaxResult fit_minmax(std::span<const Eigen::Vector3d> points, const MinMaxOptions& opts = {});

}  // namespace ahrs::calibration
