#include "ahrs/calibration/sensor_model.hpp"

namespace ahrs::calibration {

void ImuCalibration::apply(ImuSample& s) const {
  using namespace sample_flags;
  if (s.has(kHasGyro)) eig(s.gyro_rad_s) = gyro.apply(eig(s.gyro_rad_s));
  if (s.has(kHasAccel)) eig(s.accel_m_s2) = accel.apply(eig(s.accel_m_s2));
  if (s.has(kHasMag)) eig(s.mag_uT) = mag.apply(eig(s.mag_uT));
}

}  // namespace ahrs::calibration
