#include "ahrs/fusion/complementary.hpp"

#include <cmath>
#include <numbers>

namespace ahrs::fusion {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = std::numbers::pi / 180.0;

bool finite3(const Vec3& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

Quat attitude_from_accel_mag(const Eigen::Vector3d& accel_body, const Eigen::Vector3d* mag_body) {
  // The rotation taking the measured "up" (accel direction) to earth up.
  const Eigen::Vector3d up_body = accel_body.normalized();
  Quat q = Quat::FromTwoVectors(up_body, Eigen::Vector3d::UnitZ());
  if (mag_body && mag_body->squaredNorm() > 0.0) {
    const Eigen::Vector3d m = q * *mag_body;
    if (m.head<2>().squaredNorm() > 1e-12) {
      const double dpsi = std::atan2(m.x(), m.y());
      q = Quat(Eigen::AngleAxisd(dpsi, Eigen::Vector3d::UnitZ())) * q;
    }
  }
  return q.normalized();
}

ComplementaryFilter::ComplementaryFilter(const ComplementaryParams& params) : p_(params) {}

void ComplementaryFilter::reset() {
  q_ = Quat::Identity();
  initialised_ = false;
  have_last_ = false;
  flags_ = attitude_flags::kInitialising;
}

void ComplementaryFilter::initialise(const ImuSample& s) {
  const Eigen::Vector3d a = eig(s.accel_m_s2);
  if (a.norm() < 0.1 * kG) return;
  Eigen::Vector3d m = eig(s.mag_uT);
  const bool mag = p_.use_mag && s.has(sample_flags::kHasMag) && finite3(s.mag_uT);
  q_ = attitude_from_accel_mag(a, mag ? &m : nullptr);
  initialised_ = true;
  t0_ns_ = s.t_ns;
}

void ComplementaryFilter::update(const ImuSample& s) {
  using namespace sample_flags;
  flags_ &=
      ~(attitude_flags::kSampleSkipped | attitude_flags::kAccelRejected | attitude_flags::kMagUsed);
  const bool bad = s.has(kInvalid) || (have_last_ && s.t_ns <= last_t_ns_) ||
                   (s.has(kHasGyro) && !finite3(s.gyro_rad_s)) ||
                   (s.has(kHasAccel) && !finite3(s.accel_m_s2));
  if (bad) {
    flags_ |= attitude_flags::kSampleSkipped;
    return;
  }
  out_t_ns_ = s.t_ns;
  if (!initialised_) {
    if (s.has(kHasAccel)) initialise(s);
    have_last_ = true;
    last_t_ns_ = s.t_ns;
    return;
  }
  const double dt = have_last_ ? seconds_from_ns(s.t_ns - last_t_ns_) : 0.0;
  have_last_ = true;
  last_t_ns_ = s.t_ns;
  if (dt <= 0.0 || dt > 1.0) return;  // a gap longer than 1 s: keep the attitude, resume

  if (s.has(kHasGyro)) q_ = (q_ * quat_from_rotation_vector(eig(s.gyro_rad_s) * dt)).normalized();

  const bool starting = seconds_from_ns(s.t_ns - t0_ns_) < p_.init_s;
  if (!starting) flags_ &= ~attitude_flags::kInitialising;
  const double tau_acc = starting ? p_.init_tau_s : p_.tau_acc_s;
  const double tau_mag = starting ? p_.init_tau_s : p_.tau_mag_s;

  if (s.has(kHasAccel) && !s.has(kAccelSaturated)) {
    const Eigen::Vector3d a_body = eig(s.accel_m_s2);
    const double norm = a_body.norm();
    if (norm > 1e-6) {
      const Eigen::Vector3d a_earth = q_ * (a_body / norm);
      const Eigen::Vector3d axis = a_earth.cross(Eigen::Vector3d::UnitZ());
      const double err = std::atan2(axis.norm(), a_earth.z());
      const bool reject = !starting && (err > p_.acc_reject_deg * kDeg ||
                                        std::abs(norm / kG - 1.0) > p_.acc_reject_norm);
      if (reject) {
        flags_ |= attitude_flags::kAccelRejected;
      } else if (axis.norm() > 1e-12) {
        const double k = std::min(1.0, dt / tau_acc);
        q_ = (quat_from_rotation_vector(axis.normalized() * (k * err)) * q_).normalized();
      }
    }
  }
  if (p_.use_mag && s.has(kHasMag) && finite3(s.mag_uT) && !s.has(kMagOverflow)) {
    const Eigen::Vector3d m_earth = q_ * eig(s.mag_uT);
    if (m_earth.head<2>().norm() > 1e-6) {
      const double dpsi = std::atan2(m_earth.x(), m_earth.y());
      const double k = std::min(1.0, dt / tau_mag);
      q_ = (Quat(Eigen::AngleAxisd(k * dpsi, Eigen::Vector3d::UnitZ())) * q_).normalized();
      flags_ |= attitude_flags::kMagUsed;
    }
  }
}

AttitudeRecord ComplementaryFilter::estimate() const {
  AttitudeRecord r;
  r.t_ns = out_t_ns_;
  r.q_wxyz = wxyz_from_quat(canonical(q_));
  r.flags = flags_ | (initialised_ ? 0u : attitude_flags::kInitialising);
  return r;
}

}  // namespace ahrs::fusion
