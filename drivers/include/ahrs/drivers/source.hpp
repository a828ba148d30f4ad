#pragma once
// A source of IMU samples for the driver stage: the simulated IMU, a log replay, the MPU9250.
#include <cstddef>
#include <span>

#include "ahrs/core/types.hpp"

namespace ahrs::drivers {

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  // Next sample, in SI units (body frame); false when the source has ended. A live source may
  // block until the sample is due; it never allocates after start-up.
  virtual bool next(ImuSample& out) = 0;
  // Up to out.size() next samples, the same ones next() would return one by one; fewer only
  // at the end of the source (0: it has ended). For replays as fast as possible: one virtual
  // call per batch instead of per sample. Log readers override it with a copy per block.
  virtual std::size_t next_batch(std::span<ImuSample> out) {
    std::size_t n = 0;
    while (n < out.size() && next(out[n])) ++n;
    return n;
  }
};

}  // namespace ahrs::drivers
