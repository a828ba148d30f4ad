#pragma once
// The lab's 2-D least-squares ellipse fit (ECE167 lab 3, parts 1 and 3):
//   (x - x0)^2 / a^2 + (y - y0)^2 / b^2 = R^2 with R = 1, expanded to the linear model
//   x^2 = [x, -y^2, y, 1] k,  k = (2 x0, a^2/b^2, 2 a^2/b^2 y0, a^2 R^2 - x0^2 - a^2/b^2 y0^2)
// solved by least squares (MATLAB's k = M \ x.^2), then x0 = k1/2, y0 = k3/(2 k2),
// a = sqrt(k4 + x0^2 + k2 y0^2), b = a / sqrt(k2).
#include <array>
#include <span>

#include <Eigen/Core>

namespace ahrs::calibration {

struct Ellipse2dFit {
  std::array<double, 4> k{};
  double x0 = 0.0, y0 = 0.0, a = 0.0, b = 0.0;
  double residual_rms = 0.0;  // RMS of ((x-x0)/a)^2 + ((y-y0)/b)^2 - 1 over the points
  // Calibrated point: ((x - x0) / a, (y - y0) / b) lies on the unit circle.
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    return {(p.x() - x0) / a, (p.y() - y0) / b};
  }
};

// Throws Error on fewer than 5 points, non-finite values or data that are no axis-aligned
// ellipse (a^2 / b^2 or a^2 not positive).
Ellipse2dFit fit_ellipse2d(std::span<const Eigen::Vector2d> points);

}  // namespace ahrs::calibration
