#include "runner.hpp"

#include "ahrs/calibration/calibration_file.hpp"

namespace ahrs::app {

void RawOptions::add_to(CLI::App& cmd) {
  cmd.add_option("--columns", columns,
                 "headerless CSV: comma-separated column names (gx,gy,gz,ax,ay,az,mx,my,mz,"
                 "t_s,t_ns,temp_c,skip)");
  cmd.add_option("--rate", rate_hz, "headerless CSV: sample rate [Hz] when there is no time column")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--gyro-lsb-per-dps", gyro_lsb_per_dps, "raw gyro scale [LSB/(deg/s)]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd.add_option("--accel-lsb-per-g", accel_lsb_per_g, "raw accel scale [LSB/g]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd.add_option("--mag-ut-per-lsb", mag_uT_per_lsb, "raw mag scale [uT/LSB]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd.add_flag("--skip-bad", lenient,
               "flag malformed lines and go on (default: stop at the first with an error)");
}

drivers::LogReadOptions RawOptions::to_read_options() const {
  drivers::LogReadOptions o;
  o.lenient = lenient;
  if (!columns.empty()) {
    drivers::RawCsvSpec spec;
    spec.columns = drivers::parse_raw_columns(columns);
    spec.rate_hz = rate_hz;
    spec.gyro_lsb_per_dps = gyro_lsb_per_dps;
    spec.accel_lsb_per_g = accel_lsb_per_g;
    spec.mag_uT_per_lsb = mag_uT_per_lsb;
    o.raw = spec;
  }
  return o;
}

ReplayStats replay_log(drivers::LogReader& log, const calibration::ImuCalibration& cal,
                       fusion::AttitudeFilter& filter, drivers::EstimateCsvWriter* out,
                       EarthFrame frame) {
  ReplayStats st;
  ImuSample s;
  while (log.next(s)) {
    const ImuSample raw = s;
    cal.apply(s);
    filter.update(s);
    AttitudeRecord r = filter.estimate();
    r.t_ns = s.t_ns;
    r.seq = st.samples++;
    if (s.has(sample_flags::kInvalid) || (r.flags & attitude_flags::kSampleSkipped)) ++st.skipped;
    if (raw.has(sample_flags::kHasTruth)) {
      const Quat q_est = quat_from_wxyz(r.q_wxyz), q_ref = quat_from_wxyz(raw.truth_q_wxyz);
      st.rmse_all.add(q_est, q_ref);
      if (raw.has(sample_flags::kMovement)) st.rmse_movement.add(q_est, q_ref);
    }
    if (out) {
      if (frame == EarthFrame::kNed)
        r.q_wxyz = wxyz_from_quat(canonical(enu_to_ned(quat_from_wxyz(r.q_wxyz))));
      out->write(r);
    }
  }
  st.bad_records = log.bad_records();
  return st;
}

calibration::ImuCalibration load_calibration_or_identity(const std::string& path) {
  if (path.empty()) return {};
  return calibration::load_calibration(path);
}

}  // namespace ahrs::app
