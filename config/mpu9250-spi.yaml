# ahrs run --config config/mpu9250-spi.yaml
# An MPU9250 (or MPU9255) on the Raspberry Pi's SPI0, chip select CE0 (/dev/spidev0.0).
# Over SPI the AK8963 is reached through the MPU9250's internal I2C master (mag: master).
# Wiring, permissions and the systemd service: docs/mpu9250.md.
run:
  driver: mpu9250
  duration_s: 0        # until stopped
  print_rate_hz: 2

mpu9250:
  bus: spi
  device: /dev/spidev0.0
  spi_config_clock_hz: 1000000   # datasheet: all registers at <= 1 MHz
  spi_data_clock_hz: 10000000    # sensor and FIFO reads (<= 20 MHz; lower on long wires)
  gyro_range_dps: 2000
  accel_range_g: 16
  gyro_dlpf_hz: 184
  accel_dlpf_hz: 218
  rate_hz: 1000
  read_mode: fifo
  mag: master
  mag_rate_hz: 100
  retries: 3
  reinit_after_failures: 5
  max_reinit_attempts: 20
  data_timeout_s: 0.05

fusion:
  use_mag: true

calibration:
  file: ""

output:
  frame: enu
