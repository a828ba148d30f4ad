#pragma once
// Gyroscope bias (lab part 5) and scale factor from known rotations (lab part 6).
//   bias  = mean of a static recording (per axis)
//   angle = sum_k (w_k - bias) dt,  dt = 1 / rate_hz   (the lab's MATLAB used 0.01 s for data
//           logged every 20 ms, halving every angle)
//   turns = differences between consecutive rest plateaus of the integrated angle about the
//           turned axis, small steps (pauses, corrections) merged into the turn they belong to;
//           scale = measured angle / true angle per turn (A_ii = 1 / mean scale)
// Rates in any consistent unit (counts or rad/s); angles come out in that unit times seconds.
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace ahrs::calibration {

struct GyroBiasResult {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d std = Eigen::Vector3d::Zero();             // sample standard deviation
  Eigen::Vector3d standard_error = Eigen::Vector3d::Zero();  // std / sqrt(n)
  std::size_t used = 0;
};

// Throws Error on fewer than 2 finite samples.
GyroBiasResult gyro_bias(std::span<const Eigen::Vector3d> rate);

struct GyroTurn {
  std::size_t begin = 0, end = 0;  // samples between the two rest plateaus
  double angle = 0.0;              // plateau difference [rate unit * s]
  bool saturated = false;          // a sample in the turn was at the sensor's limit
};

struct GyroScaleOptions {
  double rate_hz = 50.0;  // sample rate of the recording [Hz]
  // Rest when |w - bias| about the turned axis stays below this for rest_s; in the rate's
  // unit. Raising it finds rests in a shakier hand and cuts the slow ends of turns. A hand
  // holding the board at +-90 deg wobbles by 2..10 deg/s (the lab's files): with 3 % of the
  // peak most holds were missed and turns merged.
  double rest_threshold = 0.0;  // 0: 15 % of the largest |w - bias| on the axis
  double rest_s = 0.2;          // shortest rest between two turns [s]
  // Steps between plateaus below this fraction of the largest are corrections or pauses
  // within a turn: the shorter of the two plateaus is dropped, merging the step into a turn.
  double min_turn_fraction = 0.5;
  int axis = -1;  // turned axis 0..2; -1: the axis with the largest integrated |w - bias|
};

struct GyroScaleResult {
  int axis = 0;
  std::vector<GyroTurn> turns;  // every turn found (saturated ones flagged)
  double mean_abs_angle = 0.0;  // over the unsaturated turns [rate unit * s]
  double std_abs_angle = 0.0;   // sample std over the unsaturated turns
  std::size_t used_turns = 0;
};

// `saturated` (may be empty) flags samples at the sensor's limits. Throws Error if no turn
// is found.
GyroScaleResult gyro_turns(std::span<const Eigen::Vector3d> rate, const Eigen::Vector3d& bias,
                           const std::vector<bool>& saturated, const GyroScaleOptions& opts);

}  // namespace ahrs::calibration
