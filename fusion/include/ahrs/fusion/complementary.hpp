#pragma once
// Quaternion complementary filter.
//   predict:     q <- q * exp(w dt)                          (gyro, body frame)
//   inclination: q <- exp(k_a * (a_earth x e_up)) * q        (earth frame, k_a = dt / tau_acc)
//   heading:     q <- exp(k_m * dpsi * e_up) * q             (rotation about earth up only, so
//                the magnetometer never changes roll or pitch)
// with dpsi the angle between the horizontal part of the earth-frame field and north (+y, ENU).
// Startup: the first sample with accel (and mag) sets the attitude directly; for init_s seconds
// the time constants are shortened so that a bad start converges within seconds.
#include "ahrs/fusion/filter.hpp"

namespace ahrs::fusion {

struct ComplementaryParams {
  double tau_acc_s = 2.0;
  double tau_mag_s = 6.0;
  double init_s = 2.0;
  double init_tau_s = 0.2;
  double acc_reject_deg = 20.0;   // skip accel corrections whose tilt error exceeds this
  double acc_reject_norm = 0.25;  // ...or whose |a| differs from g by this fraction
  bool use_mag = true;

  template <class V>
  void visit(V& v) {
    v("tau_acc_s", tau_acc_s,
      "inclination correction time constant [s]; raising it trusts the gyro longer",
      config::Range{0.01, 1e4});
    v("tau_mag_s", tau_mag_s,
      "heading correction time constant [s]; raising it rejects magnetic disturbances longer",
      config::Range{0.01, 1e4});
    v("init_s", init_s, "startup phase with fast corrections [s]", config::Range{0.0, 600.0});
    v("init_tau_s", init_tau_s, "time constant during startup [s]", config::Range{0.001, 100.0});
    v("acc_reject_deg", acc_reject_deg,
      "accelerometer samples disagreeing by more than this are ignored [deg]",
      config::Range{0.1, 180.0});
    v("acc_reject_norm", acc_reject_norm,
      "accelerometer samples whose norm differs from g by more than this fraction are ignored",
      config::Range{0.0, 10.0});
    v("use_mag", use_mag, "use the magnetometer for heading (false: 6D)");
  }
};

class ComplementaryFilter final : public AttitudeFilter {
 public:
  explicit ComplementaryFilter(const ComplementaryParams& params = {});
  std::string_view name() const override { return "complementary"; }
  void update(const ImuSample& sample) override;
  AttitudeRecord estimate() const override;
  void reset() override;
  FilterState save_state() const override { return {"complementary", {}}; }
  void restore_state(const FilterState&) override {}
  Vec3 gyro_bias_rad_s() const override { return {}; }
  void set_gyro_bias_rad_s(const Vec3&) override {}

  const Quat& q_earth_from_body() const { return q_; }

 private:
  void initialise(const ImuSample& s);

  ComplementaryParams p_;
  Quat q_ = Quat::Identity();
  bool initialised_ = false;
  TimeNs t0_ns_ = 0, last_t_ns_ = 0;
  bool have_last_ = false;
  std::uint32_t flags_ = attitude_flags::kInitialising;
  TimeNs out_t_ns_ = 0;
};

// Initial attitude from one accel (and optionally mag) reading: z up from accel, heading from
// the horizontal field. Returns identity-heading tilt when mag is absent.
Quat attitude_from_accel_mag(const Eigen::Vector3d& accel_body, const Eigen::Vector3d* mag_body);

}  // namespace ahrs::fusion
