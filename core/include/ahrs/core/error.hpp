#pragma once
// Errors at library boundaries: one exception type whose message already names the file, line,
// key or sample that caused it. apps/ catches it once and prints it as a single line.
#include <stdexcept>
#include <string>

namespace ahrs {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ahrs
