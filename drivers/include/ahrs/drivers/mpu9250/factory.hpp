#pragma once
// The MPU9250 as a pipeline sample source: opens the bus named by the params (i2c-dev, spidev
// or the register-level emulator), initialises the chip and returns a SampleSource. Throws
// ahrs::Error naming the device when it cannot be opened or does not answer as an MPU9250.
#include <memory>

#include "ahrs/drivers/mpu9250/params.hpp"
#include "ahrs/drivers/source.hpp"

namespace ahrs::drivers {

std::unique_ptr<SampleSource> make_mpu9250_source(const Mpu9250Params& params);

}  // namespace ahrs::drivers
