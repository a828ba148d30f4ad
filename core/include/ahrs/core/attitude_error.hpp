#pragma once
// The BROAD error metric (Laidig et al. 2021; ../shared/data/broad/README.md):
// e = q_est * q_ref^-1 (an earth-frame rotation), total = 2 acos|e_w|,
// heading = 2 atan|e_z / e_w|, inclination = 2 acos sqrt(e_w^2 + e_z^2).
// RMSE in degrees over the scored samples; undefined errors (NaN reference) are left out.
#include <cstddef>

#include "ahrs/core/frames.hpp"

namespace ahrs {

struct AttitudeErrorRad {
  double total = 0.0;
  double heading = 0.0;
  double inclination = 0.0;
};

// Errors of one sample; NaN members if either quaternion is not finite.
AttitudeErrorRad attitude_error(const Quat& q_est, const Quat& q_ref);

// Streaming RMSE accumulator for the metric above.
class AttitudeRmse {
 public:
  void add(const Quat& q_est, const Quat& q_ref);  // skips undefined errors
  std::size_t count() const { return n_; }
  double total_deg() const;
  double heading_deg() const;
  double inclination_deg() const;

 private:
  double sum_total_ = 0.0, sum_heading_ = 0.0, sum_incl_ = 0.0;
  std::size_t n_ = 0;
};

}  // namespace ahrs
