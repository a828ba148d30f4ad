// Cost of one filter update (9D unless named 6D), every filter in the same run so that the
// figures compare as ratios: BM_Mahony9D is the classic-Mahony baseline.
//   bench_fusion --benchmark_repetitions=7 --benchmark_report_aggregates_only=true
// Samples come from the simulated IMU (moving, 285.7 Hz, mag on every sample unless named
// SlowMag: 50 Hz) prepared before timing.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "ahrs/drivers/sim_imu.hpp"
#include "ahrs/fusion/ahrs_filter.hpp"
#include "ahrs/fusion/complementary.hpp"
#include "ahrs/fusion/mahony.hpp"

namespace {

std::vector<ahrs::ImuSample> simulate(double mag_rate_hz) {
  ahrs::drivers::SimParams p;
  p.rate_hz = 285.714285714;
  p.duration_s = 60.0;
  p.motion.rest_start_s = 2.0;
  p.mag.rate_hz = mag_rate_hz > 0.0 ? mag_rate_hz : p.rate_hz;
  ahrs::drivers::SimImu sim(p);
  std::vector<ahrs::ImuSample> out;
  ahrs::ImuSample s;
  while (sim.next(s)) out.push_back(s);
  return out;
}

const std::vector<ahrs::ImuSample>& samples(bool slow_mag) {
  static const std::vector<ahrs::ImuSample> every = simulate(0.0);
  static const std::vector<ahrs::ImuSample> slow = simulate(50.0);
  return slow_mag ? slow : every;
}

template <class Filter, class Params>
void run(benchmark::State& state, Params params, bool slow_mag = false) {
  const auto& data = samples(slow_mag);
  Filter filter(params);
  std::size_t i = 0;
  ahrs::TimeNs t_offset = 0;
  const ahrs::TimeNs span = data.back().t_ns + data[1].t_ns;
  for (auto _ : state) {
    ahrs::ImuSample s = data[i];
    s.t_ns += t_offset;  // keep time increasing when the recording wraps
    filter.update(s);
    benchmark::DoNotOptimize(filter);
    if (++i == data.size()) {
      i = 0;
      t_offset += span;
    }
  }
  benchmark::DoNotOptimize(filter.estimate());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_Ahrs9D(benchmark::State& state) {
  run<ahrs::fusion::AhrsFilter>(state, ahrs::fusion::AhrsParams{});
}
void BM_Ahrs6D(benchmark::State& state) {
  ahrs::fusion::AhrsParams p;
  p.use_mag = false;
  run<ahrs::fusion::AhrsFilter>(state, p);
}
void BM_Ahrs9DSlowMag(benchmark::State& state) {
  run<ahrs::fusion::AhrsFilter>(state, ahrs::fusion::AhrsParams{}, true);
}
void BM_Mahony9D(benchmark::State& state) {
  run<ahrs::fusion::MahonyFilter>(state, ahrs::fusion::MahonyParams{});
}
void BM_Complementary9D(benchmark::State& state) {
  run<ahrs::fusion::ComplementaryFilter>(state, ahrs::fusion::ComplementaryParams{});
}

// Speed reference only (not part of the product): the textbook 9D Mahony update as it is usually
// written (the well-known MahonyAHRSupdate form: normalise accel and mag, earth field reference
// from the current estimate, error = sum of cross products, proportional + integral feedback,
// first-order quaternion integration, normalise), in double, with no input guards, flags, time
// checks or outputs beyond the quaternion. It places this machine against figures for "classic
// Mahony" measured elsewhere; BM_Mahony9D is the project's own, complete filter.
struct TextbookMahony {
  double q0 = 1, q1 = 0, q2 = 0, q3 = 0;
  double ix = 0, iy = 0, iz = 0;
  double kp = 1.0, ki = 0.1;
  void update(const ahrs::ImuSample& s, double dt) {
    double gx = s.gyro_rad_s[0], gy = s.gyro_rad_s[1], gz = s.gyro_rad_s[2];
    double ax = s.accel_m_s2[0], ay = s.accel_m_s2[1], az = s.accel_m_s2[2];
    double mx = s.mag_uT[0], my = s.mag_uT[1], mz = s.mag_uT[2];
    double n = 1.0 / std::sqrt(ax * ax + ay * ay + az * az);
    ax *= n, ay *= n, az *= n;
    n = 1.0 / std::sqrt(mx * mx + my * my + mz * mz);
    mx *= n, my *= n, mz *= n;
    const double q0q0 = q0 * q0, q0q1 = q0 * q1, q0q2 = q0 * q2, q0q3 = q0 * q3, q1q1 = q1 * q1,
                 q1q2 = q1 * q2, q1q3 = q1 * q3, q2q2 = q2 * q2, q2q3 = q2 * q3, q3q3 = q3 * q3;
    // field in the earth frame, then its horizontal magnitude and vertical part as the reference
    const double hx = 2.0 * (mx * (0.5 - q2q2 - q3q3) + my * (q1q2 - q0q3) + mz * (q1q3 + q0q2));
    const double hy = 2.0 * (mx * (q1q2 + q0q3) + my * (0.5 - q1q1 - q3q3) + mz * (q2q3 - q0q1));
    const double bx = std::sqrt(hx * hx + hy * hy);
    const double bz = 2.0 * (mx * (q1q3 - q0q2) + my * (q2q3 + q0q1) + mz * (0.5 - q1q1 - q2q2));
    // estimated directions of gravity and field in the body frame
    const double vx = q1q3 - q0q2, vy = q0q1 + q2q3, vz = q0q0 - 0.5 + q3q3;
    const double wx = bx * (0.5 - q2q2 - q3q3) + bz * (q1q3 - q0q2);
    const double wy = bx * (q1q2 - q0q3) + bz * (q0q1 + q2q3);
    const double wz = bx * (q0q2 + q1q3) + bz * (0.5 - q1q1 - q2q2);
    const double ex = (ay * vz - az * vy) + (my * wz - mz * wy);
    const double ey = (az * vx - ax * vz) + (mz * wx - mx * wz);
    const double ez = (ax * vy - ay * vx) + (mx * wy - my * wx);
    ix += 2.0 * ki * ex * dt, iy += 2.0 * ki * ey * dt, iz += 2.0 * ki * ez * dt;
    gx += 2.0 * kp * ex + ix, gy += 2.0 * kp * ey + iy, gz += 2.0 * kp * ez + iz;
    gx *= 0.5 * dt, gy *= 0.5 * dt, gz *= 0.5 * dt;
    const double a = q0, b = q1, c = q2;
    q0 += -b * gx - c * gy - q3 * gz;
    q1 += a * gx + c * gz - q3 * gy;
    q2 += a * gy - b * gz + q3 * gx;
    q3 += a * gz + b * gy - c * gx;
    n = 1.0 / std::sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
    q0 *= n, q1 *= n, q2 *= n, q3 *= n;
  }
};

void BM_TextbookMahony9D(benchmark::State& state) {
  const auto& data = samples(false);
  TextbookMahony filter;
  std::size_t i = 0;
  const double dt = 1.0 / 285.714285714;
  for (auto _ : state) {
    filter.update(data[i], dt);
    benchmark::DoNotOptimize(filter);
    if (++i == data.size()) i = 0;
  }
  benchmark::DoNotOptimize(filter.q0);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

BENCHMARK(BM_TextbookMahony9D);
BENCHMARK(BM_Mahony9D);
BENCHMARK(BM_Ahrs9D);
BENCHMARK(BM_Ahrs6D);
BENCHMARK(BM_Ahrs9DSlowMag);
BENCHMARK(BM_Complementary9D);

}  // namespace

BENCHMARK_MAIN();
