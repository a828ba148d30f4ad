#include "json_out.hpp"

#include <cmath>
#include <cstdio>

namespace ahrs::app {

void print_json(const Json& j) {
  const std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::fwrite(s.data(), 1, s.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

Json rmse_json(const AttitudeRmse& r) {
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  return Json{{"total_deg", num(r.total_deg())},
              {"heading_deg", num(r.heading_deg())},
              {"inclination_deg", num(r.inclination_deg())},
              {"samples", r.count()}};
}

}  // namespace ahrs::app
