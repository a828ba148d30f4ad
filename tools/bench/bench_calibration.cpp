// Ellipsoid fits on 10 000 tumble points (30 % soft iron, |offset| = field, 1 % noise, 16-bit
// counts). Target: `best` in under 10 ms. The baseline in the same run is the lab's Dorveaux
// iteration (20 iterations); report the ratio best / dorveaux from the two lines.
#include <benchmark/benchmark.h>

#include "ahrs/calibration/ellipsoid.hpp"
#include "ahrs/calibration/tumble_sim.hpp"

namespace {

const std::vector<Eigen::Vector3d>& points() {
  static const std::vector<Eigen::Vector3d> p = [] {
    ahrs::calibration::TumbleSimParams sp;
    sp.points = 10000;
    return ahrs::calibration::simulate_tumble(sp).mag_uT();
  }();
  return p;
}

void fit(benchmark::State& state, ahrs::calibration::EllipsoidMethod m) {
  const auto& p = points();
  ahrs::calibration::EllipsoidFitOptions o;
  o.method = m;
  for (auto _ : state) {
    auto r = ahrs::calibration::fit_ellipsoid(p, o);
    benchmark::DoNotOptimize(r);
    if (!r.ok) state.SkipWithError(r.error.c_str());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(p.size()));
}

void BM_EllipsoidBest10k(benchmark::State& s) {
  fit(s, ahrs::calibration::EllipsoidMethod::kBest);
}
void BM_EllipsoidAlgebraic10k(benchmark::State& s) {
  fit(s, ahrs::calibration::EllipsoidMethod::kAlgebraic);
}
void BM_EllipsoidDorveaux10k_Baseline(benchmark::State& s) {
  fit(s, ahrs::calibration::EllipsoidMethod::kDorveaux);
}

BENCHMARK(BM_EllipsoidDorveaux10k_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EllipsoidAlgebraic10k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EllipsoidBest10k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
