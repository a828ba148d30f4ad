#pragma once
// A source of IMU samples for the driver stage: the simulated IMU, a log replay, the MPU9250.
#include "ahrs/core/types.hpp"

namespace ahrs::drivers {

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  // Next sample, in SI units (body frame); false when the source has ended. A live source may
  // block until the sample is due; it never allocates after start-up.
  virtual bool next(ImuSample& out) = 0;
};

}  // namespace ahrs::drivers
