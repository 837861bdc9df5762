"""MPU6050 on I2C: the register map (:mod:`.registers`), the FIFO driver (:mod:`.driver`), the
recorder to the canonical CSV (:mod:`.recorder`) and an emulated chip on a virtual clock
(:mod:`.emulator`)."""

from ..recording import RecordingError, RecordSummary
from .driver import FifoBlock, Mpu6050
from .emulator import EmulatedMpu6050, EmulatorViolation, NoiseSpec, VirtualClock
from .recorder import open_i2c_bus, record_mpu6050
from .registers import (DLPF_CFG_BY_ACCEL_BW_HZ, DLPF_CFG_BY_GYRO_BW_HZ, FIFO_SIZE_BYTES, SAMPLE_BYTES,
                        achievable_sample_rates_hz, gyro_output_rate_hz)

__all__ = [
    "DLPF_CFG_BY_ACCEL_BW_HZ", "DLPF_CFG_BY_GYRO_BW_HZ", "EmulatedMpu6050", "EmulatorViolation",
    "FIFO_SIZE_BYTES", "FifoBlock", "Mpu6050", "NoiseSpec", "RecordSummary", "RecordingError",
    "SAMPLE_BYTES", "VirtualClock", "achievable_sample_rates_hz", "gyro_output_rate_hz",
    "open_i2c_bus", "record_mpu6050",
]
