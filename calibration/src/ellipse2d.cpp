#include "ahrs/calibration/ellipse2d.hpp"

#include <cmath>
#include <string>

#include <Eigen/QR>

#include "ahrs/core/error.hpp"

namespace ahrs::calibration {

Ellipse2dFit fit_ellipse2d(std::span<const Eigen::Vector2d> points) {
  const auto n = static_cast<Eigen::Index>(points.size());
  if (n < 5)
    throw Error("ellipse fit needs at least 5 points, got " + std::to_string(points.size()));
  // x^2 = [x, -y^2, y, 1] k
  Eigen::MatrixXd M(n, 4);
  Eigen::VectorXd x2(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = points[static_cast<std::size_t>(i)];
    if (!p.allFinite())
      throw Error("ellipse fit: point " + std::to_string(i + 1) + " is not finite");
    M.row(i) << p.x(), -p.y() * p.y(), p.y(), 1.0;
    x2[i] = p.x() * p.x();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
  if (qr.rank() < 4)
    throw Error("ellipse fit: the points do not determine an ellipse (rank " +
                std::to_string(qr.rank()) + " of 4)");
  const Eigen::Vector4d k = qr.solve(x2);
  Ellipse2dFit f;
  for (int i = 0; i < 4; ++i) f.k[static_cast<std::size_t>(i)] = k[i];
  if (!(k[1] > 0.0))
    throw Error("ellipse fit: a^2/b^2 = " + std::to_string(k[1]) + " is not positive (no ellipse)");
  f.x0 = k[0] / 2.0;
  f.y0 = k[2] / (2.0 * k[1]);
  const double a2 = k[3] + f.x0 * f.x0 + k[1] * f.y0 * f.y0;  // a^2 R^2, R = 1
  if (!(a2 > 0.0)) throw Error("ellipse fit: a^2 = " + std::to_string(a2) + " is not positive");
  f.a = std::sqrt(a2);
  f.b = f.a / std::sqrt(k[1]);
  double e2 = 0.0;
  for (const auto& p : points) {
    const double e = f.apply(p).squaredNorm() - 1.0;
    e2 += e * e;
  }
  f.residual_rms = std::sqrt(e2 / static_cast<double>(n));
  return f;
}

}  // namespace ahrs::calibration
