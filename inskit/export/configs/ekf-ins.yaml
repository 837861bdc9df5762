# Run configuration: filterpy EKF, 15-state INS layout (position, velocity, attitude, gyro and
# accelerometer bias).
# Use:  inskit export-ekf-config report.json --config ekf-ins -o ins.yaml
schema: inskit.export_run/1
description: filterpy 15-state INS EKF, 10 ms prediction, random-walk biases
format: filterpy
layout: ins
dt_s: 0.01
measurement_rate_hz: 1.0
bias_model: random-walk
p0_source: report
