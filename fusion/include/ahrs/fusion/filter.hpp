#pragma once
// One small interface for every attitude filter. A filter consumes calibrated samples
// (gyro rad/s, accel m/s^2, mag uT, body frame) and estimates q_earth_from_body in ENU.
// Time steps come from the timestamps; a sample whose time does not increase, or whose
// vectors are not finite, is skipped and flagged (attitude_flags::kSampleSkipped): the state
// never becomes NaN.
#include <memory>
#include <string>
#include <string_view>

#include "ahrs/core/config.hpp"
#include "ahrs/core/frames.hpp"
#include "ahrs/core/types.hpp"

namespace ahrs::fusion {

class AttitudeFilter {
 public:
  virtual ~AttitudeFilter() = default;
  virtual std::string_view name() const = 0;

  // Processes one sample. No allocation.
  virtual void update(const ImuSample& sample) = 0;

  // Latest estimate: q_earth_from_body (ENU), bias, uncertainty, flags.
  virtual AttitudeRecord estimate() const = 0;

  // Back to the initial state (attitude unknown, bias as configured).
  virtual void reset() = 0;
};

}  // namespace ahrs::fusion
