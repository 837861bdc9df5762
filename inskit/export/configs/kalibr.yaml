# Run configuration: Kalibr imu.yaml (continuous densities N and K; K is the rate random walk, never B).
# Use:  inskit export-ekf-config report.json --config kalibr -o imu.yaml
schema: inskit.export_run/1
description: Kalibr imu.yaml for the camera-IMU calibration
format: kalibr
rostopic: /imu0
axis: worst
inflate: 1.0
