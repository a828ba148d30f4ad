#include "ahrs/drivers/mpu9250/factory.hpp"

#include "ahrs/core/error.hpp"
#include "ahrs/drivers/mpu9250/driver.hpp"
#include "ahrs/drivers/mpu9250/emulator.hpp"

namespace ahrs::drivers {
namespace mpu9250 {

EmulatorOptions emulator_options(const Mpu9250Params& params) {
  EmulatorOptions o;
  o.spi = params.emulator.interface == "spi";
  o.i2c_address = static_cast<std::uint8_t>(params.i2c_address);
  o.temperature_c = params.emulator.temperature_c;
  o.who_am_i = static_cast<std::uint8_t>(params.emulator.who_am_i);
  o.self_test_response_scale = params.emulator.self_test_response_scale;
  return o;
}

std::unique_ptr<RegisterBus> open_bus(const Mpu9250Params& params) {
  if (params.bus == "i2c") return std::make_unique<I2cDevBus>(params.device);
  if (params.bus == "spi")
    return std::make_unique<SpidevBus>(params.device, params.spi_config_clock_hz,
                                       params.spi_data_clock_hz);
  if (params.bus == "emulator")
    return std::make_unique<Mpu9250Emulator>(params.emulator.sim, emulator_options(params));
  throw Error("mpu9250.bus: '" + params.bus + "' is not one of: i2c, spi, emulator");
}

}  // namespace mpu9250

namespace {

// Owns the bus and the driver; with the emulator, attaches its ground truth to each sample.
class Mpu9250Source final : public SampleSource {
 public:
  explicit Mpu9250Source(const Mpu9250Params& params)
      : bus_(mpu9250::open_bus(params)),
        emulator_(dynamic_cast<mpu9250::Mpu9250Emulator*>(bus_.get())),
        driver_(*bus_, params) {
    driver_.init();
  }

  bool next(ImuSample& out) override {
    if (!driver_.next(out)) return false;
    mpu9250::EmulatorTruth truth;
    if (emulator_ && emulator_->truth_near(out.t_ns, truth)) {
      out.truth_q_wxyz = truth.q_wxyz;
      out.flags |= sample_flags::kHasTruth;
    }
    return true;
  }

 private:
  std::unique_ptr<mpu9250::RegisterBus> bus_;
  mpu9250::Mpu9250Emulator* emulator_;
  mpu9250::Mpu9250Driver driver_;
};

}  // namespace

std::unique_ptr<SampleSource> make_mpu9250_source(const Mpu9250Params& params) {
  return std::make_unique<Mpu9250Source>(params);
}

}  // namespace ahrs::drivers
