#pragma once
// The MPU9250 as a pipeline sample source: opens the bus named by the params (i2c-dev, spidev
// or the register-level emulator), initialises the chip and returns a SampleSource. Throws
// ahrs::Error naming the device when it cannot be opened or does not answer as an MPU9250.
#include <memory>

#include "ahrs/drivers/mpu9250/params.hpp"
#include "ahrs/drivers/source.hpp"

namespace ahrs::drivers {

namespace mpu9250 {
class RegisterBus;
struct EmulatorOptions;
// The bus of params.bus: I2cDevBus, SpidevBus or a Mpu9250Emulator (then fed by
// params.emulator). Throws ahrs::Error naming the device if it cannot be opened.
std::unique_ptr<RegisterBus> open_bus(const Mpu9250Params& params);
EmulatorOptions emulator_options(const Mpu9250Params& params);
}  // namespace mpu9250

// With bus: emulator the samples also carry the emulator's truth (kHasTruth).
std::unique_ptr<SampleSource> make_mpu9250_source(const Mpu9250Params& params);

}  // namespace ahrs::drivers
