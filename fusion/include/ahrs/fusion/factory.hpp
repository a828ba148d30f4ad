#pragma once
// Filter selection by name, with every filter's parameters in one config section.
#include <memory>
#include <string>

#include "ahrs/fusion/ahrs_filter.hpp"
#include "ahrs/fusion/complementary.hpp"
#include "ahrs/fusion/mahony.hpp"

namespace ahrs::fusion {

struct FusionParams {
  std::string filter = "ahrs";
  bool use_mag = true;  // 9D (true) or 6D (false), applied to whichever filter runs
  AhrsParams ahrs;
  MahonyParams mahony;
  ComplementaryParams complementary;

  template <class V>
  void visit(V& v) {
    v("filter", filter, "attitude filter", config::Choices{{"ahrs", "mahony", "complementary"}});
    v("use_mag", use_mag, "use the magnetometer (9D); false runs 6D");
    v("ahrs", ahrs, "default filter (VQF-style) parameters");
    v("mahony", mahony, "Mahony filter parameters");
    v("complementary", complementary, "complementary filter parameters");
  }
};

// Throws Error for an unknown filter name.
std::unique_ptr<AttitudeFilter> make_filter(const FusionParams& params);

}  // namespace ahrs::fusion
