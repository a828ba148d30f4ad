#pragma once
// MPU-9250 register map (InvenSense RM-MPU-9250A-00 rev 1.6) and AK8963 registers (AKM AK8963
// datasheet), only what the driver and the emulator use. Bit names follow the documents.
#include <cstdint>

namespace ahrs::drivers::mpu9250 {

// ---------------------------------------------------------------- MPU-9250 (accel/gyro die)
namespace reg {
inline constexpr std::uint8_t kSelfTestXGyro = 0x00;   // 0x00..0x02: factory self-test codes
inline constexpr std::uint8_t kSelfTestXAccel = 0x0D;  // 0x0D..0x0F
inline constexpr std::uint8_t kSmplrtDiv = 0x19;
inline constexpr std::uint8_t kConfig = 0x1A;
inline constexpr std::uint8_t kGyroConfig = 0x1B;
inline constexpr std::uint8_t kAccelConfig = 0x1C;
inline constexpr std::uint8_t kAccelConfig2 = 0x1D;
inline constexpr std::uint8_t kFifoEn = 0x23;
inline constexpr std::uint8_t kI2cMstCtrl = 0x24;
inline constexpr std::uint8_t kI2cSlv0Addr = 0x25;
inline constexpr std::uint8_t kI2cSlv0Reg = 0x26;
inline constexpr std::uint8_t kI2cSlv0Ctrl = 0x27;
inline constexpr std::uint8_t kI2cSlv4Addr = 0x31;
inline constexpr std::uint8_t kI2cSlv4Reg = 0x32;
inline constexpr std::uint8_t kI2cSlv4Do = 0x33;
inline constexpr std::uint8_t kI2cSlv4Ctrl = 0x34;
inline constexpr std::uint8_t kI2cSlv4Di = 0x35;
inline constexpr std::uint8_t kI2cMstStatus = 0x36;
inline constexpr std::uint8_t kIntPinCfg = 0x37;
inline constexpr std::uint8_t kIntEnable = 0x38;
inline constexpr std::uint8_t kIntStatus = 0x3A;
inline constexpr std::uint8_t kAccelXoutH = 0x3B;  // 0x3B..0x40 accel, 0x41..0x42 temp
inline constexpr std::uint8_t kTempOutH = 0x41;
inline constexpr std::uint8_t kGyroXoutH = 0x43;      // 0x43..0x48
inline constexpr std::uint8_t kExtSensData00 = 0x49;  // 0x49..0x60
inline constexpr std::uint8_t kI2cSlv0Do = 0x63;
inline constexpr std::uint8_t kI2cMstDelayCtrl = 0x67;
inline constexpr std::uint8_t kSignalPathReset = 0x68;
inline constexpr std::uint8_t kUserCtrl = 0x6A;
inline constexpr std::uint8_t kPwrMgmt1 = 0x6B;
inline constexpr std::uint8_t kPwrMgmt2 = 0x6C;
inline constexpr std::uint8_t kFifoCountH = 0x72;
inline constexpr std::uint8_t kFifoCountL = 0x73;
inline constexpr std::uint8_t kFifoRW = 0x74;
inline constexpr std::uint8_t kWhoAmI = 0x75;
}  // namespace reg

namespace bits {
// CONFIG
inline constexpr std::uint8_t kFifoModeKeepOldest = 1u << 6;  // full FIFO: drop new data
// GYRO_CONFIG / ACCEL_CONFIG: self-test enables (x, y, z) and FS_SEL at [4:3]
inline constexpr std::uint8_t kSelfTestXYZ = 0xE0;
inline constexpr int kFsSelShift = 3;
// FIFO_EN
inline constexpr std::uint8_t kFifoTemp = 1u << 7;
inline constexpr std::uint8_t kFifoGyroX = 1u << 6;
inline constexpr std::uint8_t kFifoGyroY = 1u << 5;
inline constexpr std::uint8_t kFifoGyroZ = 1u << 4;
inline constexpr std::uint8_t kFifoAccel = 1u << 3;
inline constexpr std::uint8_t kFifoSlv0 = 1u << 0;
// I2C_MST_CTRL
inline constexpr std::uint8_t kWaitForEs = 1u << 6;
inline constexpr std::uint8_t kI2cMstClk400kHz = 13;
// I2C_SLVx_ADDR / I2C_SLVx_CTRL
inline constexpr std::uint8_t kI2cSlvRead = 1u << 7;
inline constexpr std::uint8_t kI2cSlvEn = 1u << 7;
inline constexpr std::uint8_t kI2cSlvLengMask = 0x0F;
// I2C_MST_STATUS
inline constexpr std::uint8_t kI2cSlv4Done = 1u << 6;
inline constexpr std::uint8_t kI2cSlv4Nack = 1u << 4;
inline constexpr std::uint8_t kI2cSlv0Nack = 1u << 0;
// INT_PIN_CFG
inline constexpr std::uint8_t kIntAnyrd2Clear = 1u << 4;
inline constexpr std::uint8_t kBypassEn = 1u << 1;
// INT_ENABLE / INT_STATUS
inline constexpr std::uint8_t kFifoOflowInt = 1u << 4;
inline constexpr std::uint8_t kRawDataRdyInt = 1u << 0;
// USER_CTRL
inline constexpr std::uint8_t kUserFifoEn = 1u << 6;
inline constexpr std::uint8_t kI2cMstEn = 1u << 5;
inline constexpr std::uint8_t kI2cIfDis = 1u << 4;
inline constexpr std::uint8_t kFifoRst = 1u << 2;
inline constexpr std::uint8_t kI2cMstRst = 1u << 1;
inline constexpr std::uint8_t kSigCondRst = 1u << 0;
// PWR_MGMT_1
inline constexpr std::uint8_t kHReset = 1u << 7;
inline constexpr std::uint8_t kSleep = 1u << 6;
inline constexpr std::uint8_t kClkSelAutoPll = 1;  // PLL when ready, else internal 20 MHz
}  // namespace bits

inline constexpr std::uint8_t kWhoAmIMpu9250 = 0x71;
inline constexpr std::uint8_t kWhoAmIMpu9255 = 0x73;
inline constexpr int kFifoSizeBytes = 512;
inline constexpr double kInternalRateHz = 1000.0;  // with DLPF_CFG 1..6 (Fchoice = 11)
inline constexpr double kResetWaitS = 0.1;         // start-up time for register access, max

// Sensitivity scale factors of the datasheet (PS-MPU-9250A-01 tables 1 and 2) by FS_SEL.
inline constexpr double gyro_lsb_per_dps(int fs_sel) {
  constexpr double k[4] = {131.0, 65.5, 32.8, 16.4};
  return k[fs_sel & 3];
}
inline constexpr double accel_lsb_per_g(int fs_sel) {
  constexpr double k[4] = {16384.0, 8192.0, 4096.0, 2048.0};
  return k[fs_sel & 3];
}
// Temperature: TEMP_degC = (TEMP_OUT - RoomTemp_Offset) / Temp_Sensitivity + 21
inline constexpr double kTempSensitivityLsbPerC = 333.87;
inline constexpr double kTempReferenceC = 21.0;
// Factory self-test response from its code (AN-MPU-9250A-03): ST_OTP = 2620 * 1.01^(code - 1)
// LSB at FS_SEL = 0 (250 dps, 2 g); code 0 means no factory value.
double self_test_otp_lsb(std::uint8_t code);

// ---------------------------------------------------------------- AK8963 (magnetometer die)
inline constexpr std::uint8_t kAk8963Address = 0x0C;
namespace ak {
inline constexpr std::uint8_t kWia = 0x00;  // device ID 0x48
inline constexpr std::uint8_t kSt1 = 0x02;  // DRDY bit 0, DOR bit 1
inline constexpr std::uint8_t kHxl = 0x03;  // 0x03..0x08: X, Y, Z little-endian
inline constexpr std::uint8_t kSt2 = 0x09;  // HOFL bit 3, BITM bit 4; reading it ends a read
inline constexpr std::uint8_t kCntl1 = 0x0A;
inline constexpr std::uint8_t kCntl2 = 0x0B;  // SRST bit 0
inline constexpr std::uint8_t kAstc = 0x0C;   // SELF bit 6
inline constexpr std::uint8_t kAsax = 0x10;   // 0x10..0x12 fuse ROM sensitivity adjustment
inline constexpr std::uint8_t kCount = 0x13;

inline constexpr std::uint8_t kWiaValue = 0x48;
inline constexpr std::uint8_t kSt1Drdy = 1u << 0;
inline constexpr std::uint8_t kSt1Dor = 1u << 1;
inline constexpr std::uint8_t kSt2Hofl = 1u << 3;
inline constexpr std::uint8_t kSt2Bitm = 1u << 4;
inline constexpr std::uint8_t kCntl2Srst = 1u << 0;
inline constexpr std::uint8_t kAstcSelf = 1u << 6;
// CNTL1: BIT (bit 4: 1 = 16-bit output) | MODE[3:0]
inline constexpr std::uint8_t kCntl1Bit16 = 1u << 4;
inline constexpr std::uint8_t kModePowerDown = 0x0;
inline constexpr std::uint8_t kModeSingle = 0x1;
inline constexpr std::uint8_t kModeContinuous1 = 0x2;  // 8 Hz
inline constexpr std::uint8_t kModeContinuous2 = 0x6;  // 100 Hz
inline constexpr std::uint8_t kModeSelfTest = 0x8;
inline constexpr std::uint8_t kModeFuseRom = 0xF;
inline constexpr double kUtPerLsb16 = 0.15;    // 16-bit output
inline constexpr double kUtPerLsb14 = 0.6;     // 14-bit output
inline constexpr double kOverflowUt = 4912.0;  // |X|+|Y|+|Z| >= 4912 uT sets HOFL
// In the AK8963's own axes: H_adj = H * ((ASA - 128) / 256 + 1)
inline constexpr double sensitivity_adjustment(std::uint8_t asa) {
  return (static_cast<double>(asa) - 128.0) / 256.0 + 1.0;
}
}  // namespace ak

}  // namespace ahrs::drivers::mpu9250
