// Linux i2c-dev and spidev implementations of the MPU9250 register bus.
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "ahrs/core/error.hpp"
#include "ahrs/drivers/mpu9250/bus.hpp"
#include "ahrs/drivers/mpu9250/registers.hpp"

namespace ahrs::drivers::mpu9250 {
namespace {

int open_device(const std::string& path, const char* group) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    std::string hint;
    if (e == EACCES)
      hint = std::string(" (add the user to group '") + group +
             "' or install the udev rule, see docs/mpu9250.md)";
    else if (e == ENOENT)
      hint = std::string(" (enable the ") + (std::strcmp(group, "i2c") == 0 ? "I2C" : "SPI") +
             " interface, e.g. raspi-config or dtparam in /boot/config.txt)";
    throw Error("mpu9250: cannot open " + path + ": " + std::strerror(e) + hint);
  }
  return fd;
}

BusStatus status_from_errno(int e) {
  switch (e) {
    case ENXIO:      // no acknowledge of the address
    case EREMOTEIO:  // no acknowledge of data
      return BusStatus::kNack;
    case ETIMEDOUT:
    case EAGAIN:  // arbitration lost / bus busy
      return BusStatus::kTimeout;
    default:
      return BusStatus::kIoError;
  }
}

TimeNs monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void sleep_for_ns(TimeNs d) {
  if (d <= 0) return;
  timespec ts{static_cast<time_t>(d / kNsPerS), static_cast<long>(d % kNsPerS)};
  while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) == EINTR) {
  }
}

}  // namespace

// ---------------------------------------------------------------- i2c-dev
I2cDevBus::I2cDevBus(const std::string& path) : path_(path), fd_(open_device(path, "i2c")) {
  // Transfer timeout in units of 10 ms; the driver retries itself, the adapter does not.
  (void)::ioctl(fd_, I2C_TIMEOUT, 2);
  (void)::ioctl(fd_, I2C_RETRIES, 0);
}

I2cDevBus::~I2cDevBus() {
  if (fd_ >= 0) ::close(fd_);
}

BusStatus I2cDevBus::read(std::uint8_t device, std::uint8_t reg, std::uint8_t* data,
                          std::size_t n) {
  // One combined transaction: START addr+W reg, repeated START addr+R data..., STOP.
  std::uint8_t reg_byte = reg;
  i2c_msg msgs[2]{};
  msgs[0].addr = device;
  msgs[0].flags = 0;
  msgs[0].len = 1;
  msgs[0].buf = &reg_byte;
  msgs[1].addr = device;
  msgs[1].flags = I2C_M_RD;
  msgs[1].len = static_cast<std::uint16_t>(n);
  msgs[1].buf = data;
  i2c_rdwr_ioctl_data x{msgs, 2};
  if (::ioctl(fd_, I2C_RDWR, &x) < 0) return status_from_errno(errno);
  return BusStatus::kOk;
}

BusStatus I2cDevBus::write(std::uint8_t device, std::uint8_t reg, std::uint8_t value) {
  std::uint8_t buf[2] = {reg, value};
  i2c_msg msg{};
  msg.addr = device;
  msg.flags = 0;
  msg.len = 2;
  msg.buf = buf;
  i2c_rdwr_ioctl_data x{&msg, 1};
  if (::ioctl(fd_, I2C_RDWR, &x) < 0) return status_from_errno(errno);
  return BusStatus::kOk;
}

TimeNs I2cDevBus::now_ns() {
  return monotonic_ns();
}
void I2cDevBus::sleep_ns(TimeNs d) {
  sleep_for_ns(d);
}

// ---------------------------------------------------------------- spidev
SpidevBus::SpidevBus(const std::string& path, double config_clock_hz, double data_clock_hz)
    : path_(path),
      fd_(open_device(path, "spi")),
      config_hz_(static_cast<std::uint32_t>(config_clock_hz)),
      data_hz_(static_cast<std::uint32_t>(data_clock_hz)),
      speed_hz_(config_hz_) {
  std::uint8_t mode = SPI_MODE_3;  // CPOL = 1, CPHA = 1
  std::uint8_t bits = 8;
  if (::ioctl(fd_, SPI_IOC_WR_MODE, &mode) < 0 ||
      ::ioctl(fd_, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0 ||
      ::ioctl(fd_, SPI_IOC_WR_MAX_SPEED_HZ, &data_hz_) < 0) {
    const int e = errno;
    ::close(fd_);
    throw Error("mpu9250: cannot configure " + path + " (mode 3, 8 bits): " + std::strerror(e));
  }
}

SpidevBus::~SpidevBus() {
  if (fd_ >= 0) ::close(fd_);
}

void SpidevBus::set_speed(BusSpeed speed) {
  speed_hz_ = speed == BusSpeed::kData ? data_hz_ : config_hz_;
}

BusStatus SpidevBus::read(std::uint8_t device, std::uint8_t reg, std::uint8_t* data,
                          std::size_t n) {
  if (device == kAk8963Address) return BusStatus::kNack;  // not on the SPI bus
  if (n > kMaxTransfer) return BusStatus::kIoError;
  tx_[0] = spi_address_byte(reg, true);
  std::memset(tx_ + 1, 0, n);
  spi_ioc_transfer t{};
  t.tx_buf = reinterpret_cast<std::uintptr_t>(tx_);
  t.rx_buf = reinterpret_cast<std::uintptr_t>(rx_);
  t.len = static_cast<std::uint32_t>(n + 1);
  t.speed_hz = speed_hz_;
  t.bits_per_word = 8;
  if (::ioctl(fd_, SPI_IOC_MESSAGE(1), &t) < 0) return status_from_errno(errno);
  std::memcpy(data, rx_ + 1, n);
  return BusStatus::kOk;
}

BusStatus SpidevBus::write(std::uint8_t device, std::uint8_t reg, std::uint8_t value) {
  if (device == kAk8963Address) return BusStatus::kNack;
  tx_[0] = spi_address_byte(reg, false);
  tx_[1] = value;
  spi_ioc_transfer t{};
  t.tx_buf = reinterpret_cast<std::uintptr_t>(tx_);
  t.rx_buf = reinterpret_cast<std::uintptr_t>(rx_);
  t.len = 2;
  t.speed_hz = speed_hz_;
  t.bits_per_word = 8;
  if (::ioctl(fd_, SPI_IOC_MESSAGE(1), &t) < 0) return status_from_errno(errno);
  return BusStatus::kOk;
}

TimeNs SpidevBus::now_ns() {
  return monotonic_ns();
}
void SpidevBus::sleep_ns(TimeNs d) {
  sleep_for_ns(d);
}

}  // namespace ahrs::drivers::mpu9250
