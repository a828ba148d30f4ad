# ahrs configuration (the embedded default; `ahrs config --defaults` prints it).
# Units: time s, angles deg, rates deg/s, mag uT, accel m/s^2.

# what `ahrs run` drives and how fast
run:
  # sample source (sim | replay)
  driver: "sim"

  # log file for the replay driver
  log: ""

  # replay/sim pace: 1 live, N times faster, 0 as fast as possible [range 0.0 .. 1e+06]
  speed: 1.0

  # stop after this much sensor time, 0 = until the source ends [s] [range 0.0 .. 1e+09]
  duration_s: 15.0

  # attitude lines printed per second of sensor time [Hz] [range 0.0 .. 1000.0]
  print_rate_hz: 4.0

# simulated IMU (driver: sim, and `ahrs sim`)
sim:
  # gyro/accel sample rate [Hz] [range 1.0 .. 1e+05]
  rate_hz: 100.0

  # length of the simulated run, 0 = endless [s] [range 0.0 .. 1e+09]
  duration_s: 60.0

  # random seed (same seed, same samples)
  seed: 1

  # motion profile
  motion:
    # motion profile (static | rotate | tumble)
    kind: "rotate"

    # peak angular rate of the motion [deg/s] [range 0.0 .. 2000.0]
    max_rate_dps: 90.0

    # rest before the motion starts [s] [range 0.0 .. 1e+06]
    rest_start_s: 5.0

    # rest at the end of the run [s] [range 0.0 .. 1e+06]
    rest_end_s: 2.0

    # amplitude of linear acceleration while moving [m/s^2] [range 0.0 .. 100.0]
    lin_acc_m_s2: 0.5

    # initial heading, ENU yaw [deg] [range -360.0 .. 360.0]
    initial_yaw_deg: 30.0

    # initial roll [deg] [range -180.0 .. 180.0]
    initial_roll_deg: 0.0

    # initial pitch [deg] [range -90.0 .. 90.0]
    initial_pitch_deg: 0.0

  # gyroscope errors
  gyro:
    # initial gyro bias per axis [deg/s] [range -100.0 .. 100.0]
    bias_dps: [0.5, -0.3, 0.2]

    # bias random walk [deg/s/sqrt(s)] [range 0.0 .. 10.0]
    bias_rw_dps_per_sqrt_s: 0.002

    # white noise per sample, 1 sigma [deg/s] [range 0.0 .. 100.0]
    noise_dps: 0.05

    # scale-factor error per axis (0.01 = +1 %) [range -0.5 .. 0.5]
    scale_error: [0.0, 0.0, 0.0]

    # axis misalignment as a rotation vector [rad] [range -0.5 .. 0.5]
    misalignment_rad: [0.0, 0.0, 0.0]

    # full-scale range [deg/s] [range 1.0 .. 1e+05]
    range_dps: 2000.0

  # accelerometer errors
  accel:
    # accelerometer offset per axis [m/s^2] [range -50.0 .. 50.0]
    bias_m_s2: [0.0, 0.0, 0.0]

    # white noise per sample, 1 sigma [m/s^2] [range 0.0 .. 50.0]
    noise_m_s2: 0.02

    # scale-factor error per axis [range -0.5 .. 0.5]
    scale_error: [0.0, 0.0, 0.0]

    # full-scale range [g] [range 0.1 .. 1000.0]
    range_g: 16.0

  # magnetometer errors and earth field
  mag:
    # earth field magnitude [uT] [range 1.0 .. 200.0]
    field_uT: 48.0

    # field inclination, positive downwards [deg] [range -90.0 .. 90.0]
    dip_deg: 60.0

    # hard-iron offset per axis [uT] [range -1000.0 .. 1000.0]
    hard_iron_uT: [0.0, 0.0, 0.0]

    # soft-iron matrix S (rows), measured = S m + h [range -10.0 .. 10.0]
    soft_iron: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]

    # white noise per sample, 1 sigma [uT] [range 0.0 .. 100.0]
    noise_uT: 0.3

    # magnetometer output rate [Hz] [range 0.1 .. 10000.0]
    rate_hz: 100.0

    # time of a hard-iron jump (magnet attached), 0 = never [s] [range 0.0 .. 1e+09]
    jump_time_s: 0.0

    # hard iron added at the jump [uT] [range -1000.0 .. 1000.0]
    jump_hard_iron_uT: [0.0, 0.0, 0.0]

# attitude filter
fusion:
  # attitude filter (ahrs | mahony | complementary)
  filter: "ahrs"

  # use the magnetometer (9D); false runs 6D
  use_mag: true

  # default filter (VQF-style) parameters
  ahrs:
    # inclination low-pass time constant [s]; raising it trusts the gyro longer [range 0.05 .. 1000.0]
    tau_acc_s: 3.0

    # heading correction time constant [s]; raising it smooths heading, follows drift less [range 0.05 .. 1000.0]
    tau_mag_s: 9.0

    # use the magnetometer for heading (false: 6D)
    use_mag: true

    # learn the gyro bias at rest
    rest_bias_estimation: true

    # learn the gyro bias in motion
    motion_bias_estimation: true

    # initial bias uncertainty [deg/s]; raising it learns the first bias faster [range 0.0 .. 100.0]
    bias_sigma_init_dps: 0.5

    # time for the bias uncertainty to grow by 0.1 deg/s [s]; raising it assumes a steadier bias [range 0.1 .. 1e+06]
    bias_forgetting_time_s: 100.0

    # largest bias estimate [deg/s] [range 0.0 .. 100.0]
    bias_clip_dps: 2.0

    # bias uncertainty in motion [deg/s]; raising it trusts motion updates less [range 1e-04 .. 100.0]
    bias_sigma_motion_dps: 0.1

    # vertical/horizontal bias learning ratio in motion; raising it learns vertical bias faster [range 1e-10 .. 1.0]
    bias_vertical_forgetting_factor: 1e-04

    # gyro scale/misalignment uncertainty (fraction); raising it learns bias in motion only when moving slowly [range 0.0 .. 1.0]
    bias_motion_scale_error: 0.005

    # bias uncertainty at rest [deg/s]; raising it learns more slowly at rest [range 1e-04 .. 100.0]
    bias_sigma_rest_dps: 0.03

    # 9D vertical-bias uncertainty from heading corrections [deg/s], 0 = off; raising it makes the magnetometer move the bias less [range 0.0 .. 100.0]
    bias_sigma_mag_dps: 0.0

    # stillness needed before rest is detected [s] [range 0.0 .. 100.0]
    rest_min_s: 1.5

    # low-pass of the rest detector [s] [range 0.01 .. 100.0]
    rest_filter_tau_s: 0.5

    # rest: largest gyro deviation [deg/s]; raising it detects rest in more motion [range 0.0 .. 100.0]
    rest_th_gyro_dps: 2.0

    # rest: largest accel deviation [m/s^2]; raising it detects rest in more motion [range 0.0 .. 100.0]
    rest_th_acc_m_s2: 0.5

    # accel samples this far from the low-pass are left out (taps) [m/s^2], 0 = off [range 0.0 .. 1000.0]
    acc_reject_m_s2: 0.0

    # detect and ignore magnetic disturbances (field norm and dip)
    mag_disturbance_rejection: true

    # low-pass of the current field norm/dip [s] [range 0.0 .. 100.0]
    mag_current_tau_s: 0.05

    # adaptation time of the reference field [s] [range 0.01 .. 1e+05]
    mag_ref_tau_s: 20.0

    # allowed relative field-norm deviation; raising it rejects fewer disturbances [range 0.0 .. 10.0]
    mag_norm_th: 0.1

    # allowed dip deviation [deg]; raising it rejects fewer disturbances [range 0.0 .. 180.0]
    mag_dip_th_deg: 10.0

    # stable new field needed before it is accepted [s] [range 0.0 .. 1e+05]
    mag_new_time_s: 20.0

    # same for the first field after start [s] [range 0.0 .. 1e+05]
    mag_new_first_time_s: 5.0

    # only motion this fast counts towards accepting a new field [deg/s] [range 0.0 .. 10000.0]
    mag_new_min_gyro_dps: 20.0

    # undisturbed time before the mag is used again [s] [range 0.0 .. 10000.0]
    mag_min_undisturbed_s: 0.5

    # longest full rejection of a disturbed field [s]; then the gain is reduced [range 0.0 .. 1e+05]
    mag_max_rejection_s: 60.0

    # heading gain divisor after the longest rejection, also the recovery speed [range 1.0 .. 10000.0]
    mag_rejection_factor: 2.0

    # weakest field accepted as the earth field [uT]; lowering it lets more disturbances in [range 0.0 .. 1e+06]
    mag_earth_min_uT: 20.0

    # strongest field accepted as the earth field [uT]; raising it lets more disturbances in [range 0.0 .. 1e+06]
    mag_earth_max_uT: 70.0

    # longest time step integrated; longer gaps hold the attitude [s] [range 1e-04 .. 10000.0]
    max_dt_s: 1.0

  # Mahony filter parameters
  mahony:
    # inclination time constant (k_P = 1/tau) [s]; raising it trusts the gyro longer [range 0.01 .. 10000.0]
    tau_acc_s: 5.0

    # heading time constant [s]; raising it suffers less from magnetic disturbances [range 0.01 .. 10000.0]
    tau_mag_s: 10.0

    # integral time of the bias estimate [s]; raising it smooths and slows the bias [range 0.01 .. 1e+06]
    bias_tau_s: 200.0

    # the bias integrates only while the tilt/heading error is below this [deg] (anti-windup) [range 0.0 .. 180.0]
    bias_max_error_deg: 30.0

    # largest bias estimate [deg/s] [range 0.0 .. 100.0]
    bias_clip_dps: 5.0

    # accel samples whose norm differs from g by more than this fraction are not used [range 0.0 .. 10.0]
    acc_reject_norm: 0.2

    # weakest field used for heading [uT] [range 0.0 .. 1e+06]
    mag_min_uT: 20.0

    # strongest field used for heading [uT] [range 0.0 .. 1e+06]
    mag_max_uT: 70.0

    # startup phase with fast corrections [s] [range 0.0 .. 600.0]
    init_s: 2.0

    # time constant during startup [s] [range 0.001 .. 100.0]
    init_tau_s: 0.2

    # longest time step integrated [s] [range 1e-04 .. 10000.0]
    max_dt_s: 1.0

    # use the magnetometer for heading (false: 6D)
    use_mag: true

  # complementary filter parameters
  complementary:
    # inclination correction time constant [s]; raising it trusts the gyro longer [range 0.01 .. 10000.0]
    tau_acc_s: 5.0

    # heading correction time constant [s]; raising it rejects magnetic disturbances longer [range 0.01 .. 10000.0]
    tau_mag_s: 6.0

    # startup phase with fast corrections [s] [range 0.0 .. 600.0]
    init_s: 2.0

    # time constant during startup [s] [range 0.001 .. 100.0]
    init_tau_s: 0.2

    # accel fully trusted while its norm is within this fraction of g, not at all beyond twice it; raising it corrects tilt under stronger acceleration [range 0.0 .. 10.0]
    acc_trust_norm: 0.1

    # accel fully trusted while it disagrees with the estimate by less than this, not at all beyond twice it [deg]; raising it corrects tilt under stronger acceleration [range 0.01 .. 180.0]
    acc_trust_deg: 10.0

    # longest time without tilt correction before the accel is trusted again [s] [range 0.0 .. 1e+05]
    acc_max_reject_s: 10.0

    # weakest field used for heading [uT] [range 0.0 .. 1e+06]
    mag_min_uT: 20.0

    # strongest field used for heading [uT] [range 0.0 .. 1e+06]
    mag_max_uT: 70.0

    # rest: largest gyro deviation from its mean [deg/s]; raising it learns bias in more motion [range 0.0 .. 100.0]
    rest_gyro_dps: 1.0

    # rest: largest accel deviation from its mean [m/s^2]; raising it learns bias in more motion [range 0.0 .. 100.0]
    rest_acc_m_s2: 0.3

    # stillness needed before the bias is learned [s] [range 0.0 .. 100.0]
    rest_min_s: 1.0

    # averaging time of the gyro bias at rest [s]; raising it smooths, learns slower [range 0.01 .. 1e+05]
    bias_tau_s: 5.0

    # largest bias learned [deg/s] [range 0.0 .. 100.0]
    bias_clip_dps: 5.0

    # longest time step integrated [s] [range 1e-04 .. 10000.0]
    max_dt_s: 1.0

    # use the magnetometer for heading (false: 6D)
    use_mag: true

# sensor calibration
calibration:
  # calibration YAML written by `ahrs calibrate` (empty: none)
  file: ""

# output conventions
output:
  # earth frame of the published attitude (enu | ned)
  frame: "enu"
