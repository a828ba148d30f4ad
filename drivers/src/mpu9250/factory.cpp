#include "ahrs/drivers/mpu9250/factory.hpp"

#include "ahrs/core/error.hpp"

namespace ahrs::drivers {

std::unique_ptr<SampleSource> make_mpu9250_source(const Mpu9250Params& params) {
  throw Error("mpu9250: driver for " + params.device + " is not built yet (work in progress)");
}

}  // namespace ahrs::drivers
