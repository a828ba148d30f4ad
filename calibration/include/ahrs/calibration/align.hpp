#pragma once
// Magnetometer-to-accelerometer misalignment (the lab's follow-on exercise AlignMasterSlave):
// find the rotation R with m_accel_axes = R m_mag_axes from simultaneous calibrated samples,
// by iterated Wahba problems (Markley's SVD solution):
//   1. per sample, the attitude C_i (earth <- body) from g_e <-> a_i (master, weight 1) and
//      m_e <-> R m_i (slave, weight mag_weight);
//   2. R = argmin sum |C_i^T m_e - R m_i|^2 (Wahba again, over all samples);
// repeated until R changes by less than tolerance. ENU references: g_e = (0, 0, 1),
// m_e = (0, cos dip, -sin dip); the dip is re-estimated every iteration unless given.
#include <span>

#include <Eigen/Core>

namespace ahrs::calibration {

struct AlignOptions {
  int max_iterations = 200;
  double tolerance_rad = 1e-10;  // stop when R changes by less than this angle
  double dip_deg = 1000.0;       // field inclination [deg]; |dip| > 90: estimate from the data
  // Weight of the magnetometer in the per-sample attitude; raising it lets the (possibly
  // misaligned) mag tilt the attitude, lowering it trusts the accelerometer more.
  double mag_weight = 0.1;
};

struct AlignResult {
  Eigen::Matrix3d R_accel_from_mag = Eigen::Matrix3d::Identity();
  double angle_deg = 0.0;  // rotation angle of R
  double dip_deg = 0.0;    // the dip used at the end
  // Spread (std) of the angle between a and m before and after the alignment [deg]: a fixed
  // field makes it constant when the axes agree.
  double angle_spread_before_deg = 0.0, angle_spread_after_deg = 0.0;
  int iterations = 0;
  bool converged = false;
  std::size_t used = 0;
};

// Throws Error on mismatched lengths or fewer than 10 finite pairs.
AlignResult align_mag_to_accel(std::span<const Eigen::Vector3d> accel,
                               std::span<const Eigen::Vector3d> mag, const AlignOptions& opts = {});

}  // namespace ahrs::calibration
