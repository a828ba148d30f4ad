// The emulator against the register map: the driver tests rely on it being faithful.
#include <gtest/gtest.h>

#include "rig.hpp"

namespace ahrs::drivers::mpu9250 {
namespace {

constexpr std::uint8_t kMpu = 0x68;
constexpr TimeNs kMs = 1'000'000;

std::uint8_t rd1(Mpu9250Emulator& e, std::uint8_t r, std::uint8_t dev = kMpu) {
  std::uint8_t v = 0xEE;
  EXPECT_EQ(e.read(dev, r, &v, 1), BusStatus::kOk) << "register " << int(r);
  return v;
}

TEST(Mpu9250Emulator, ResetValuesFollowTheRegisterMap) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  EXPECT_EQ(rd1(e, reg::kPwrMgmt1), 0x01);
  EXPECT_EQ(rd1(e, reg::kWhoAmI), 0x71);
  for (std::uint8_t r : {reg::kSmplrtDiv, reg::kConfig, reg::kGyroConfig, reg::kAccelConfig,
                         reg::kUserCtrl, reg::kFifoEn, reg::kIntPinCfg, reg::kIntEnable})
    EXPECT_EQ(rd1(e, r), 0x00) << int(r);
  // Reset after changes: registers back, inaccessible for 50 ms.
  ASSERT_EQ(e.write(kMpu, reg::kSmplrtDiv, 9), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kPwrMgmt1, bits::kHReset), BusStatus::kOk);
  std::uint8_t v = 0;
  EXPECT_EQ(e.read(kMpu, reg::kSmplrtDiv, &v, 1), BusStatus::kNack);
  e.sleep_ns(60 * kMs);
  EXPECT_EQ(rd1(e, reg::kSmplrtDiv), 0);
  EXPECT_EQ(rd1(e, reg::kPwrMgmt1), 0x01);
}

TEST(Mpu9250Emulator, BurstReadsAutoIncrementExceptFifoRW) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  const std::uint8_t vals[5] = {4, 0x43, 0x08, 0x10, 0x05};
  for (int i = 0; i < 5; ++i)
    ASSERT_EQ(e.write(kMpu, reg::kSmplrtDiv + i, vals[i]), BusStatus::kOk);
  std::uint8_t back[5] = {};
  ASSERT_EQ(e.read(kMpu, reg::kSmplrtDiv, back, 5), BusStatus::kOk);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(back[i], vals[i]);

  // FIFO with accel only: 6 bytes a sample at 1 kHz / (1 + 4) = 200 Hz.
  ASSERT_EQ(e.write(kMpu, reg::kFifoEn, bits::kFifoAccel), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kUserCtrl, bits::kUserFifoEn), BusStatus::kOk);
  e.sleep_ns(50 * kMs);
  std::uint8_t cnt[2];
  ASSERT_EQ(e.read(kMpu, reg::kFifoCountH, cnt, 2), BusStatus::kOk);
  const int count = (cnt[0] << 8) | cnt[1];
  EXPECT_EQ(count, 60);  // 10 samples
  std::uint8_t fifo[12], accel[6];
  ASSERT_EQ(e.read(kMpu, reg::kFifoRW, fifo, 12), BusStatus::kOk);
  ASSERT_EQ(e.read(kMpu, reg::kAccelXoutH, accel, 6), BusStatus::kOk);
  for (int i = 0; i < 6; ++i) {  // a still sensor: every packet equals the output registers
    EXPECT_EQ(fifo[i], accel[i]);
    EXPECT_EQ(fifo[6 + i], accel[i]);
  }
  EXPECT_EQ(e.fifo_count(), 48u);
}

TEST(Mpu9250Emulator, DataReadyAndOverflowBitsClearOnRead) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  e.sleep_ns(2 * kMs);
  EXPECT_EQ(rd1(e, reg::kIntStatus) & bits::kRawDataRdyInt, bits::kRawDataRdyInt);
  EXPECT_EQ(rd1(e, reg::kIntStatus), 0);
  // 14-byte packets into the 512-byte FIFO at 1 kHz: full after 37 ms.
  ASSERT_EQ(e.write(kMpu, reg::kFifoEn, 0xF8), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kUserCtrl, bits::kUserFifoEn), BusStatus::kOk);
  e.sleep_ns(30 * kMs);
  EXPECT_EQ(rd1(e, reg::kIntStatus) & bits::kFifoOflowInt, 0);
  EXPECT_EQ(e.fifo_count(), 30u * 14u);
  e.sleep_ns(10 * kMs);
  EXPECT_EQ(e.fifo_count(), 512u);
  EXPECT_EQ(rd1(e, reg::kIntStatus) & bits::kFifoOflowInt, bits::kFifoOflowInt);
  ASSERT_EQ(e.write(kMpu, reg::kUserCtrl, bits::kUserFifoEn | bits::kFifoRst), BusStatus::kOk);
  EXPECT_EQ(e.fifo_count(), 0u);
  EXPECT_EQ(rd1(e, reg::kUserCtrl), bits::kUserFifoEn);  // FIFO_RST clears itself
}

TEST(Mpu9250Emulator, Ak8963OnlyVisibleThroughBypassOnI2c) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  std::uint8_t v = 0;
  EXPECT_EQ(e.read(kAk8963Address, ak::kWia, &v, 1), BusStatus::kNack);
  ASSERT_EQ(e.write(kMpu, reg::kIntPinCfg, bits::kBypassEn), BusStatus::kOk);
  EXPECT_EQ(rd1(e, ak::kWia, kAk8963Address), ak::kWiaValue);
  ASSERT_EQ(e.write(kMpu, reg::kUserCtrl, bits::kI2cMstEn), BusStatus::kOk);  // master takes it
  EXPECT_EQ(e.read(kAk8963Address, ak::kWia, &v, 1), BusStatus::kNack);

  EmulatorOptions spi;
  spi.spi = true;
  Mpu9250Emulator s(test::quiet_motion(), spi);
  ASSERT_EQ(s.write(kMpu, reg::kIntPinCfg, bits::kBypassEn), BusStatus::kOk);
  EXPECT_EQ(s.read(kAk8963Address, ak::kWia, &v, 1), BusStatus::kNack);
}

TEST(Mpu9250Emulator, Slv4TransferFinishesAtTheNextCycle) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  ASSERT_EQ(e.write(kMpu, reg::kUserCtrl, bits::kI2cMstEn), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kI2cSlv4Addr, kAk8963Address | 0x80), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kI2cSlv4Reg, ak::kWia), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kI2cSlv4Ctrl, bits::kI2cSlvEn), BusStatus::kOk);
  EXPECT_EQ(rd1(e, reg::kI2cMstStatus) & bits::kI2cSlv4Done, 0);
  e.sleep_ns(kMs);
  EXPECT_EQ(rd1(e, reg::kI2cMstStatus), bits::kI2cSlv4Done);
  EXPECT_EQ(rd1(e, reg::kI2cMstStatus), 0);  // cleared by reading
  EXPECT_EQ(rd1(e, reg::kI2cSlv4Di), ak::kWiaValue);
  EXPECT_EQ(rd1(e, reg::kI2cSlv4Ctrl) & bits::kI2cSlvEn, 0);
  // A wrong address NACKs.
  ASSERT_EQ(e.write(kMpu, reg::kI2cSlv4Addr, 0x0D | 0x80), BusStatus::kOk);
  ASSERT_EQ(e.write(kMpu, reg::kI2cSlv4Ctrl, bits::kI2cSlvEn), BusStatus::kOk);
  e.sleep_ns(kMs);
  EXPECT_EQ(rd1(e, reg::kI2cMstStatus), bits::kI2cSlv4Done | bits::kI2cSlv4Nack);
}

TEST(Mpu9250Emulator, Ak8963FuseRomModesAndSt2Release) {
  EmulatorOptions o;
  o.asa = {0x90, 0xA0, 0xB0};
  Mpu9250Emulator e(test::quiet_motion(), o);
  ASSERT_EQ(e.write(kMpu, reg::kIntPinCfg, bits::kBypassEn), BusStatus::kOk);
  const std::uint8_t ak = kAk8963Address;
  EXPECT_EQ(rd1(e, ak::kAsax, ak), 0);  // fuse ROM hidden outside its mode
  ASSERT_EQ(e.write(ak, ak::kCntl1, ak::kModeFuseRom), BusStatus::kOk);
  EXPECT_EQ(rd1(e, ak::kAsax, ak), 0x90);
  EXPECT_EQ(rd1(e, ak::kAsax + 2, ak), 0xB0);
  EXPECT_EQ(e.ak_mode_violations(), 0);
  ASSERT_EQ(e.write(ak, ak::kCntl1, 0x16), BusStatus::kOk);  // without power-down first
  EXPECT_EQ(e.ak_mode_violations(), 1);
  ASSERT_EQ(e.write(ak, ak::kCntl1, 0x00), BusStatus::kOk);
  e.sleep_ns(kMs);
  ASSERT_EQ(e.write(ak, ak::kCntl1, 0x16), BusStatus::kOk);
  EXPECT_EQ(e.ak_mode_violations(), 1);
  EXPECT_EQ(rd1(e, ak::kSt1, ak), 0);
  e.sleep_ns(11 * kMs);
  EXPECT_EQ(rd1(e, ak::kSt1, ak), ak::kSt1Drdy);
  // Read the data but not ST2: the chip protects them and skips the next measurements.
  std::uint8_t d[6];
  ASSERT_EQ(e.read(ak, ak::kHxl, d, 6), BusStatus::kOk);
  e.sleep_ns(30 * kMs);
  EXPECT_EQ(rd1(e, ak::kSt1, ak), ak::kSt1Dor);                  // skipped, no new data
  EXPECT_EQ(rd1(e, ak::kSt2, ak) & ak::kSt2Bitm, ak::kSt2Bitm);  // releases
  e.sleep_ns(11 * kMs);
  EXPECT_EQ(rd1(e, ak::kSt1, ak) & ak::kSt1Drdy, ak::kSt1Drdy);
}

TEST(Mpu9250Emulator, HoflWhenTheFieldExceedsTheRange) {
  SimParams sim = test::quiet_motion();
  sim.mag.hard_iron_uT = {3000.0, -2500.0, 0.0};
  Mpu9250Emulator e(sim, {});
  ASSERT_EQ(e.write(kMpu, reg::kIntPinCfg, bits::kBypassEn), BusStatus::kOk);
  ASSERT_EQ(e.write(kAk8963Address, ak::kCntl1, 0x16), BusStatus::kOk);
  e.sleep_ns(11 * kMs);
  std::uint8_t d[8];
  ASSERT_EQ(e.read(kAk8963Address, ak::kSt1, d, 8), BusStatus::kOk);
  EXPECT_EQ(d[0] & ak::kSt1Drdy, ak::kSt1Drdy);
  EXPECT_EQ(d[7] & ak::kSt2Hofl, ak::kSt2Hofl);
}

TEST(Mpu9250Emulator, FaultInjection) {
  Mpu9250Emulator e(test::quiet_motion(), {});
  std::uint8_t v = 0;
  e.inject_nacks(2);
  EXPECT_EQ(e.read(kMpu, reg::kWhoAmI, &v, 1), BusStatus::kNack);
  EXPECT_EQ(e.write(kMpu, reg::kSmplrtDiv, 3), BusStatus::kNack);
  EXPECT_EQ(rd1(e, reg::kSmplrtDiv), 0);  // the NACKed write had no effect
  e.stick_bus_for(10 * kMs);
  const TimeNs t0 = e.now_ns();
  EXPECT_EQ(e.read(kMpu, reg::kWhoAmI, &v, 1), BusStatus::kTimeout);
  EXPECT_GE(e.now_ns() - t0, e.options().timeout_ns);
  e.sleep_ns(10 * kMs);
  e.set_who_am_i(0x70);
  EXPECT_EQ(rd1(e, reg::kWhoAmI), 0x70);
  EXPECT_EQ(e.read(0x69, reg::kWhoAmI, &v, 1), BusStatus::kNack);  // wrong address
}

}  // namespace
}  // namespace ahrs::drivers::mpu9250
