// Cost of one filter update (9D unless named 6D), every filter in the same run so that the
// figures compare as ratios: BM_Mahony9D is the classic-Mahony baseline.
//   bench_fusion --benchmark_repetitions=7 --benchmark_report_aggregates_only=true
// Samples come from the simulated IMU (moving, 285.7 Hz, mag on every sample unless named
// SlowMag: 50 Hz) prepared before timing.
#include <benchmark/benchmark.h>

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

BENCHMARK(BM_Mahony9D);
BENCHMARK(BM_Ahrs9D);
BENCHMARK(BM_Ahrs6D);
BENCHMARK(BM_Ahrs9DSlowMag);
BENCHMARK(BM_Complementary9D);

}  // namespace

BENCHMARK_MAIN();
