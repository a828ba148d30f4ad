#include "ahrs/core/frames.hpp"

#include <cmath>

#include "ahrs/core/error.hpp"

namespace ahrs {

EarthFrame parse_earth_frame(std::string_view name) {
  if (name == "enu" || name == "ENU") return EarthFrame::kEnu;
  if (name == "ned" || name == "NED") return EarthFrame::kNed;
  throw Error("unknown earth frame '" + std::string(name) + "' (expected enu or ned)");
}

std::string_view to_string(EarthFrame frame) {
  return frame == EarthFrame::kEnu ? "enu" : "ned";
}

Quat q_ned_from_enu() {
  const double s = std::sqrt(0.5);
  return Quat(0.0, s, s, 0.0);
}

Quat enu_to_ned(const Quat& q_enu_from_body) {
  return q_ned_from_enu() * q_enu_from_body;
}
Quat ned_to_enu(const Quat& q_ned_from_body) {
  return q_ned_from_enu().conjugate() * q_ned_from_body;
}
Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu) {
  return {v_enu.y(), v_enu.x(), -v_enu.z()};
}

EulerZyx euler_from_quat(const Quat& q_in) {
  const Quat q = q_in.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  EulerZyx e;
  e.roll_rad = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double sp = std::clamp(2.0 * (w * y - z * x), -1.0, 1.0);
  e.pitch_rad = std::asin(sp);
  e.yaw_rad = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return e;
}

Quat quat_from_euler(const EulerZyx& e) {
  return Quat(Eigen::AngleAxisd(e.yaw_rad, Eigen::Vector3d::UnitZ()) *
              Eigen::AngleAxisd(e.pitch_rad, Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(e.roll_rad, Eigen::Vector3d::UnitX()));
}

Quat canonical(const Quat& q) {
  Quat n = q.normalized();
  if (n.w() < 0.0) n.coeffs() = -n.coeffs();
  return n;
}

double angle_between(const Quat& a, const Quat& b) {
  // 2 atan2(|v|, |w|) of the relative rotation: accurate for small angles too (acos is not).
  const Quat d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Quat quat_from_rotation_vector(const Eigen::Vector3d& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-12) {
    return Quat(1.0, 0.5 * rotvec.x(), 0.5 * rotvec.y(), 0.5 * rotvec.z()).normalized();
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Quat(std::cos(0.5 * angle), s * rotvec.x(), s * rotvec.y(), s * rotvec.z());
}

}  // namespace ahrs
