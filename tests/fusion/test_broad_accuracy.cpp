// BROAD accuracy (../shared/data/broad, 14 trials) of every filter with its shipped defaults:
// the acceptance floors of issue 4 (VQF's figures for the default, Mahony's published 6.55 for
// the classic filters) and < 10 deg on every trial for the default in 9D.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <thread>

#include "ahrs/drivers/log_io.hpp"
#include "fusion_test_util.hpp"
#include "test_support.hpp"

namespace ahrs::test {
namespace {

struct Trial {
  std::string name;
  std::vector<ImuSample> samples;
};

// All trials, read once (about 0.5 s).
const std::vector<Trial>& trials() {
  static const std::vector<Trial> all = [] {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(broad_dir()))
      if (e.path().extension() == ".csv" && e.path().filename() != "trials.csv")
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::vector<Trial> out(files.size());
    auto read = [&](std::size_t i) {
      auto log = drivers::open_log(files[i].string());
      out[i].name = files[i].stem().string();
      ImuSample s;
      while (log->next(s)) out[i].samples.push_back(s);
    };
    std::thread t([&] {
      for (std::size_t i = 0; i < files.size(); i += 2) read(i);
    });
    for (std::size_t i = 1; i < files.size(); i += 2) read(i);
    t.join();
    return out;
  }();
  return all;
}

// Total RMSE [deg] over the movement phase, per trial.
std::vector<double> score(const std::string& filter, bool use_mag) {
  const auto& ts = trials();
  std::vector<double> total(ts.size());
  auto run = [&](std::size_t i) {
    auto f = make(filter, use_mag);
    AttitudeRmse rmse;
    for (const auto& s : ts[i].samples) {
      f->update(s);
      if (s.has(sample_flags::kHasTruth) && s.has(sample_flags::kMovement))
        rmse.add(quat_from_wxyz(f->estimate().q_wxyz), quat_from_wxyz(s.truth_q_wxyz));
    }
    total[i] = rmse.total_deg();
  };
  std::thread t([&] {
    for (std::size_t i = 0; i < ts.size(); i += 2) run(i);
  });
  for (std::size_t i = 1; i < ts.size(); i += 2) run(i);
  t.join();
  return total;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

void print(const std::string& what, const std::vector<double>& v) {
  std::printf("%s: mean %.3f deg; per trial:", what.c_str(), mean(v));
  for (double x : v) std::printf(" %.2f", x);
  std::printf("\n");
}

TEST(BroadAccuracy, HasTheFourteenTrials) {
  ASSERT_EQ(trials().size(), 14u);
}

TEST(BroadAccuracy, DefaultFilterBeatsVqf9D) {
  const auto r = score("ahrs", true);
  print("ahrs 9D", r);
  EXPECT_LE(mean(r), 2.44);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_LT(r[i], 10.0) << trials()[i].name;
}

TEST(BroadAccuracy, DefaultFilterBeatsVqf6D) {
  const auto r = score("ahrs", false);
  print("ahrs 6D", r);
  EXPECT_LE(mean(r), 4.37);
}

TEST(BroadAccuracy, DefaultIsTheAhrsFilter) {
  EXPECT_EQ(fusion::FusionParams{}.filter, "ahrs");
  EXPECT_EQ(fusion::make_filter(fusion::FusionParams{})->name(), "ahrs");
}

TEST(BroadAccuracy, MahonyBeatsPublishedMahony9D) {
  const auto r = score("mahony", true);
  print("mahony 9D", r);
  EXPECT_LT(mean(r), 6.55);
}

TEST(BroadAccuracy, ComplementaryBeatsPublishedMahony) {
  const auto r9 = score("complementary", true);
  print("complementary 9D", r9);
  EXPECT_LT(mean(r9), 6.55);
  const auto r6 = score("complementary", false);
  print("complementary 6D", r6);
  EXPECT_LT(mean(r6), 6.55);
}

}  // namespace
}  // namespace ahrs::test
