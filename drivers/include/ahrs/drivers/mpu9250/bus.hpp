#pragma once
// The register bus the MPU9250 driver talks through: register writes, auto-increment burst
// reads, and the clock of the world the bus lives in (the real monotonic clock on Linux, the
// simulated clock of the emulator, so that tests run faster than real time). Errors are values:
// the driver retries, counts and re-initialises; no exceptions on the sample path.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ahrs/core/time.hpp"

namespace ahrs::drivers::mpu9250 {

enum class BusStatus : std::uint8_t { kOk, kNack, kTimeout, kIoError };
const char* to_string(BusStatus s);

// SPI runs configuration at <= 1 MHz and sensor/FIFO reads faster (datasheet 20 MHz max).
enum class BusSpeed : std::uint8_t { kConfig, kData };

class RegisterBus {
 public:
  virtual ~RegisterBus() = default;
  // Reads n bytes starting at register `reg` of the device at 7-bit address `device` (the
  // MPU9250, or the AK8963 at 0x0C when it is visible through bypass on an I2C bus).
  virtual BusStatus read(std::uint8_t device, std::uint8_t reg, std::uint8_t* data,
                         std::size_t n) = 0;
  virtual BusStatus write(std::uint8_t device, std::uint8_t reg, std::uint8_t value) = 0;
  virtual void set_speed(BusSpeed /*speed*/) {}
  // Over SPI only the MPU9250 is reachable: the AK8963 needs the internal I2C master.
  virtual bool is_spi() const = 0;
  virtual std::string describe() const = 0;  // for messages: "/dev/i2c-1 address 0x68"
  virtual TimeNs now_ns() = 0;
  virtual void sleep_ns(TimeNs duration_ns) = 0;
};

// Linux i2c-dev: /dev/i2c-N, reads as one I2C_RDWR combined write-then-read transaction.
// The constructor opens the device (ahrs::Error naming it and the fix on failure).
class I2cDevBus final : public RegisterBus {
 public:
  explicit I2cDevBus(const std::string& path);
  ~I2cDevBus() override;
  I2cDevBus(const I2cDevBus&) = delete;
  I2cDevBus& operator=(const I2cDevBus&) = delete;
  BusStatus read(std::uint8_t device, std::uint8_t reg, std::uint8_t* data, std::size_t n) override;
  BusStatus write(std::uint8_t device, std::uint8_t reg, std::uint8_t value) override;
  bool is_spi() const override { return false; }
  std::string describe() const override { return path_; }
  TimeNs now_ns() override;
  void sleep_ns(TimeNs duration_ns) override;

 private:
  std::string path_;
  int fd_ = -1;
};

// Linux spidev: /dev/spidevB.C, SPI mode 3, MSB first, 8 bits; register address with bit 7
// set for a read, then n dummy bytes clocking the data out (auto-increment).
class SpidevBus final : public RegisterBus {
 public:
  SpidevBus(const std::string& path, double config_clock_hz, double data_clock_hz);
  ~SpidevBus() override;
  SpidevBus(const SpidevBus&) = delete;
  SpidevBus& operator=(const SpidevBus&) = delete;
  BusStatus read(std::uint8_t device, std::uint8_t reg, std::uint8_t* data, std::size_t n) override;
  BusStatus write(std::uint8_t device, std::uint8_t reg, std::uint8_t value) override;
  void set_speed(BusSpeed speed) override;
  bool is_spi() const override { return true; }
  std::string describe() const override { return path_; }
  TimeNs now_ns() override;
  void sleep_ns(TimeNs duration_ns) override;

  static constexpr std::size_t kMaxTransfer = 1024;  // bytes after the address byte

 private:
  std::string path_;
  int fd_ = -1;
  std::uint32_t config_hz_, data_hz_, speed_hz_;
  std::uint8_t tx_[kMaxTransfer + 1]{};
  std::uint8_t rx_[kMaxTransfer + 1]{};
};

// The first byte of an SPI transfer: register address, bit 7 = read.
constexpr std::uint8_t spi_address_byte(std::uint8_t reg, bool read) {
  return static_cast<std::uint8_t>(read ? (reg | 0x80u) : (reg & 0x7Fu));
}

}  // namespace ahrs::drivers::mpu9250
