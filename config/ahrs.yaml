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
  # attitude filter (complementary)
  filter: "complementary"

  # use the magnetometer (9D); false runs 6D
  use_mag: true

  # complementary filter parameters
  complementary:
    # inclination correction time constant [s]; raising it trusts the gyro longer [range 0.01 .. 10000.0]
    tau_acc_s: 2.0

    # heading correction time constant [s]; raising it rejects magnetic disturbances longer [range 0.01 .. 10000.0]
    tau_mag_s: 6.0

    # startup phase with fast corrections [s] [range 0.0 .. 600.0]
    init_s: 2.0

    # time constant during startup [s] [range 0.001 .. 100.0]
    init_tau_s: 0.2

    # accelerometer samples disagreeing by more than this are ignored [deg] [range 0.1 .. 180.0]
    acc_reject_deg: 20.0

    # accelerometer samples whose norm differs from g by more than this fraction are ignored [range 0.0 .. 10.0]
    acc_reject_norm: 0.25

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
