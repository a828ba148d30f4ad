# ahrs run --config config/mpu9250-i2c.yaml
# An MPU9250 (or MPU9255) on the Raspberry Pi's I2C bus 1 (header pins 3/5), AD0 low.
# Wiring, permissions and the systemd service: docs/mpu9250.md. Every key not given here keeps
# its default (`ahrs config --defaults` lists them all with comments).
run:
  driver: mpu9250
  duration_s: 0        # until stopped
  print_rate_hz: 2

mpu9250:
  bus: i2c
  device: /dev/i2c-1
  i2c_address: 104     # 0x68 (AD0 low); 105 = 0x69 with AD0 high
  gyro_range_dps: 2000
  accel_range_g: 16
  gyro_dlpf_hz: 184
  accel_dlpf_hz: 218
  rate_hz: 1000        # 400 kHz I2C carries 1 kHz with the magnetometer through the FIFO
  read_mode: fifo
  mag: master          # or bypass: the AK8963 read directly at 0x0C
  mag_rate_hz: 100
  retries: 3
  reinit_after_failures: 5
  max_reinit_attempts: 20
  data_timeout_s: 0.05

fusion:
  use_mag: true

calibration:
  file: ""             # calibration YAML from `ahrs calibrate` (recommended for the mag)

output:
  frame: enu
