#pragma once
// One JSON object on stdout for --json (nlohmann_json).
#include <nlohmann/json.hpp>

#include "ahrs/core/attitude_error.hpp"

namespace ahrs::app {

using Json = nlohmann::ordered_json;

void print_json(const Json& j);  // one line on stdout
Json rmse_json(const AttitudeRmse& r);

}  // namespace ahrs::app
