#include "ahrs/fusion/factory.hpp"

#include "ahrs/core/error.hpp"

namespace ahrs::fusion {

std::unique_ptr<AttitudeFilter> make_filter(const FusionParams& params) {
  if (params.filter == "ahrs") {
    AhrsParams p = params.ahrs;
    p.use_mag = p.use_mag && params.use_mag;
    return std::make_unique<AhrsFilter>(p);
  }
  if (params.filter == "mahony") {
    MahonyParams p = params.mahony;
    p.use_mag = p.use_mag && params.use_mag;
    return std::make_unique<MahonyFilter>(p);
  }
  if (params.filter == "complementary") {
    ComplementaryParams p = params.complementary;
    p.use_mag = p.use_mag && params.use_mag;
    return std::make_unique<ComplementaryFilter>(p);
  }
  throw Error("fusion.filter: unknown filter '" + params.filter + "'");
}

}  // namespace ahrs::fusion
