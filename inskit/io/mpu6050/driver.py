"""MPU6050 register map and FIFO driver over any smbus2-compatible bus.

Register addresses, bit fields, scales, the DLPF table (all in :mod:`.registers`) and the
sample-rate formula are from the Register Map RM-MPU-6000A-00 rev 4.2 and the Product
Specification PS-MPU-6000A-00 rev 3.4 (see docs/datasheet-mpu6050.md). The driver reads accel +
temp + gyro (14 bytes a sample) through the FIFO so that no sample is lost between polls, and
detects FIFO overflows.

The bus is any object with :class:`smbus2.SMBus`'s methods (``read_byte_data``,
``write_byte_data``, ``read_i2c_block_data``); the same code runs on a real ``/dev/i2c-N`` and on
:class:`inskit.io.mpu6050.emulator.EmulatedMpu6050`.
"""

from __future__ import annotations

import logging
import math
import operator
import time
from dataclasses import dataclass
from typing import Callable, TypeVar

import numpy as np

from ..._frozen import ValueEquality
from ...errors import ConfigError, DeviceError
from ...units import (
    MPU6050_ACCEL_LSB_PER_G,
    MPU6050_GYRO_LSB_PER_DPS,
    MPU6050_TEMP_LSB_PER_C,
    MPU6050_TEMP_OFFSET_C,
    RAD_PER_DEG,
    STANDARD_GRAVITY_M_S2,
)
from .registers import (
    ACCEL_CONFIG, CLKSEL_PLL_XGYRO, CONFIG, DLPF_CFG_BY_ACCEL_BW_HZ, DLPF_CFG_BY_GYRO_BW_HZ,
    FIFO_COUNTH, FIFO_EN, FIFO_EN_ACCEL, FIFO_EN_TEMP, FIFO_EN_XG, FIFO_EN_YG, FIFO_EN_ZG,
    FIFO_R_W, FIFO_SIZE_BYTES, GYRO_CONFIG, INT_ENABLE, INT_FIFO_OFLOW, INT_STATUS,
    PWR_DEVICE_RESET, PWR_MGMT_1, PWR_SLEEP, SAMPLE_BYTES, SMPLRT_DIV, USER_CTRL,
    USER_CTRL_FIFO_EN, USER_CTRL_FIFO_RESET, WHO_AM_I, WHO_AM_I_MPU6050, _AFS_SEL_BY_G,
    _CHUNK_BYTES, _FS_SEL_BY_DPS, achievable_sample_rates_hz, gyro_output_rate_hz,
)

__all__ = ["FifoBlock", "Mpu6050"]

log = logging.getLogger(__name__)

# Start-up waits: device reset needs ~100 ms in practice (i2cdevlib waits 50-100 ms); gyro
# start-up time is 30 ms typical (PS section 6.1), PLL locking is included in it.
_RESET_WAIT_S = 0.1
_WAKE_WAIT_S = 0.05

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class FifoBlock(ValueEquality):
    """Samples read from the FIFO in one :meth:`Mpu6050.read_samples` call, in SI units.

    Attributes
    ----------
    gyro_rad_s : ndarray, shape (n, 3)
        Angular rate [rad/s].
    accel_m_s2 : ndarray, shape (n, 3)
        Specific force [m/s^2].
    temp_c : ndarray, shape (n,)
        Die temperature [deg C].
    raw : ndarray of int16, shape (n, 7)
        Counts in FIFO order: accel x, y, z, temp, gyro x, y, z.
    gap_samples : int
        Samples lost just before the first sample of this block (FIFO overflow or a resync after
        a failed FIFO read), estimated from host time at the configured rate; 0 if none.
    overflow : bool
        True if the FIFO overflowed (the gap, if any, comes from an overflow).
    host_t_s : float
        Host clock time [s] when the block was read.
    """

    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    temp_c: np.ndarray
    raw: np.ndarray
    gap_samples: int
    overflow: bool
    host_t_s: float

    @property
    def samples(self) -> int:
        """Number of samples in the block."""
        return int(self.raw.shape[0])


class Mpu6050:
    """An MPU6050 on an I2C bus, read through its FIFO.

    Parameters
    ----------
    bus : object
        Anything with smbus2.SMBus's ``read_byte_data``, ``write_byte_data`` and
        ``read_i2c_block_data`` (block reads are never longer than 32 bytes).
    address : int
        7-bit I2C address, 0x68 (AD0 low) or 0x69 (AD0 high).
    clock : object, optional
        Has ``monotonic()`` [s] and ``sleep(s)``; defaults to the :mod:`time` module.
    max_retries : int
        A bus transfer failing with OSError is retried up to this many times before DeviceError.

    Raises
    ------
    DeviceError
        No answer at the address, or WHO_AM_I is not 0x68, or the chip does not wake up.

    Notes
    -----
    Construction resets the chip (PWR_MGMT_1 DEVICE_RESET) and wakes it with the PLL X-gyro clock
    (CLKSEL = 1), which the datasheet recommends over the internal 8 MHz oscillator for stability.
    """

    def __init__(self, bus, address: int = 0x68, *, clock=None, max_retries: int = 3) -> None:
        self.bus = bus
        self.address = _whole(address, "I2C address", 0, 0x7F, "a 7-bit integer such as 0x68")
        self.clock = clock if clock is not None else time
        self.max_retries = _whole(max_retries, "max_retries", 0, None, "an integer >= 0")
        self.retries = 0
        self.overflows = 0
        self.resyncs = 0
        self._sample_rate_hz: float | None = None
        self._gyro_scale = 0.0
        self._accel_scale = 0.0
        self._reset_host_t_s = 0.0
        self._read_since_reset = 0
        self._failed_fifo_reads = 0
        self._pending_gap = 0

        try:
            who = self._read_byte(WHO_AM_I)
        except DeviceError as exc:
            raise DeviceError(
                f"no device answers at I2C address 0x{self.address:02x} ({exc.__cause__}); check "
                "the wiring and the address (0x68 with AD0 low, 0x69 with AD0 high; i2cdetect -y N)"
            ) from exc
        if who != WHO_AM_I_MPU6050:
            raise DeviceError(
                f"device at I2C address 0x{self.address:02x} answered WHO_AM_I = 0x{who:02x}, "
                f"expected 0x{WHO_AM_I_MPU6050:02x} (MPU6050); check the address and the chip"
            )
        self._write_byte(PWR_MGMT_1, PWR_DEVICE_RESET)
        self.clock.sleep(_RESET_WAIT_S)
        self._write_byte(PWR_MGMT_1, CLKSEL_PLL_XGYRO)
        self.clock.sleep(_WAKE_WAIT_S)
        pwr = self._read_byte(PWR_MGMT_1)
        if pwr & (PWR_SLEEP | 0x07) != CLKSEL_PLL_XGYRO:
            raise DeviceError(
                f"MPU6050 at 0x{self.address:02x} did not wake up: PWR_MGMT_1 reads 0x{pwr:02x} "
                f"after writing 0x{CLKSEL_PLL_XGYRO:02x}"
            )

    # ------------------------------------------------------------------ configuration
    @property
    def sample_rate_hz(self) -> float:
        """Configured sample rate [Hz] (exactly gyro output rate / (1 + SMPLRT_DIV))."""
        if self._sample_rate_hz is None:
            raise ConfigError("the MPU6050 is not configured yet: call configure() first")
        return self._sample_rate_hz

    @property
    def fifo_reset_host_t_s(self) -> float:
        """Host clock time [s] of the last FIFO reset (start of the current gap-free segment)."""
        return self._reset_host_t_s

    @property
    def configured(self) -> bool:
        """True after :meth:`configure`."""
        return self._sample_rate_hz is not None

    def configure(
        self,
        *,
        sample_rate_hz: float,
        gyro_range_dps: int = 250,
        accel_range_g: int = 2,
        dlpf_hz: int | None = 42,
    ) -> None:
        """Set rate, ranges and DLPF, enable the FIFO for accel + temp + gyro, and reset it.

        Parameters
        ----------
        sample_rate_hz : float
            Must equal gyro output rate / (1 + SMPLRT_DIV) for an integer SMPLRT_DIV in 0..255
            (RM 4.2): gyro output rate 8 kHz with the DLPF off, 1 kHz with it on.
        gyro_range_dps : int
            Full scale [deg/s]: 250, 500, 1000 or 2000.
        accel_range_g : int
            Full scale [g]: 2, 4, 8 or 16.
        dlpf_hz : int or None
            Gyro bandwidth [Hz] from the DLPF table (RM 4.3): 188, 98, 42, 20, 10, 5, or 256 /
            None for the DLPF off (DLPF_CFG 0); the accel bandwidths of the same rows (260, 184,
            94, 44, 21) are accepted too.

        Raises
        ------
        ConfigError
            A value the chip cannot honour exactly; the message lists the valid or nearest ones.
        """
        dlpf_cfg = self._dlpf_cfg(dlpf_hz)
        div = self._smplrt_div(sample_rate_hz, dlpf_cfg)
        if gyro_range_dps not in _FS_SEL_BY_DPS:
            raise ConfigError(
                f"gyro range {gyro_range_dps} deg/s is not available; choose one of "
                f"{', '.join(map(str, _FS_SEL_BY_DPS))} deg/s"
            )
        if accel_range_g not in _AFS_SEL_BY_G:
            raise ConfigError(
                f"accelerometer range {accel_range_g} g is not available; choose one of "
                f"{', '.join(map(str, _AFS_SEL_BY_G))} g"
            )
        # Stop the FIFO while reconfiguring so it never holds samples of two configurations.
        self._write_byte(USER_CTRL, 0)
        self._write_byte(FIFO_EN, 0)
        settings = (
            (SMPLRT_DIV, div),
            (CONFIG, dlpf_cfg),
            (GYRO_CONFIG, _FS_SEL_BY_DPS[gyro_range_dps] << 3),
            (ACCEL_CONFIG, _AFS_SEL_BY_G[accel_range_g] << 3),
            (INT_ENABLE, INT_FIFO_OFLOW),
        )
        for reg, value in settings:
            self._write_byte(reg, value)
            back = self._read_byte(reg)
            if back != value:
                raise DeviceError(
                    f"MPU6050 at 0x{self.address:02x}: register 0x{reg:02x} reads 0x{back:02x} "
                    f"after writing 0x{value:02x}; the chip is not responding correctly"
                )
        self._write_byte(FIFO_EN, FIFO_EN_TEMP | FIFO_EN_XG | FIFO_EN_YG | FIFO_EN_ZG | FIFO_EN_ACCEL)
        self._sample_rate_hz = gyro_output_rate_hz(dlpf_cfg) / (1 + div)
        self._gyro_scale = RAD_PER_DEG / MPU6050_GYRO_LSB_PER_DPS[gyro_range_dps]
        self._accel_scale = STANDARD_GRAVITY_M_S2 / MPU6050_ACCEL_LSB_PER_G[accel_range_g]
        self.gyro_range_dps = gyro_range_dps
        self.accel_range_g = accel_range_g
        self.dlpf_cfg = dlpf_cfg
        self.smplrt_div = div
        self._pending_gap = 0
        self._reset_fifo()

    def register_settings(self) -> tuple[tuple[str, int], ...]:
        """The configuration fields as written and read back by :meth:`configure` (RM 4.2-4.5):
        ``DLPF_CFG`` (CONFIG bits 2:0), ``SMPLRT_DIV``, ``FS_SEL`` (GYRO_CONFIG bits 4:3) and
        ``AFS_SEL`` (ACCEL_CONFIG bits 4:3), in that order; what a recorder writes above its rows
        so that the log says which filter and ranges made it (docs/datasheet-mpu6050.md §7)."""
        if not self._gyro_scale:
            raise ConfigError("the MPU6050 is not configured yet: call configure() first")
        return (("DLPF_CFG", int(self.dlpf_cfg)), ("SMPLRT_DIV", int(self.smplrt_div)),
                ("FS_SEL", _FS_SEL_BY_DPS[self.gyro_range_dps]), ("AFS_SEL", _AFS_SEL_BY_G[self.accel_range_g]))

    @staticmethod
    def _dlpf_cfg(dlpf_hz) -> int:
        if dlpf_hz is None:
            return 0
        # both columns of the table name a setting unambiguously (10 and 5 Hz are in both)
        for table in (DLPF_CFG_BY_GYRO_BW_HZ, DLPF_CFG_BY_ACCEL_BW_HZ):
            if dlpf_hz in table and not isinstance(dlpf_hz, bool):
                return table[dlpf_hz]
        valid = ", ".join(map(str, DLPF_CFG_BY_GYRO_BW_HZ))
        accel = ", ".join(map(str, DLPF_CFG_BY_ACCEL_BW_HZ))
        raise ConfigError(
            f"DLPF bandwidth {dlpf_hz} Hz is not in the MPU6050 table; choose one of {valid} Hz "
            f"(gyro bandwidth; 256 or none = DLPF off) or the accel bandwidths {accel} Hz"
        )

    @staticmethod
    def _smplrt_div(sample_rate_hz: float, dlpf_cfg: int) -> int:
        base = gyro_output_rate_hz(dlpf_cfg)
        if not (isinstance(sample_rate_hz, (int, float)) and math.isfinite(sample_rate_hz)
                and sample_rate_hz > 0):
            raise ConfigError(f"sample rate must be a positive number of Hz, got {sample_rate_hz!r}")
        div_f = base / sample_rate_hz - 1.0
        div = round(div_f)
        # 1e-9 relative: lets rates such as 1000/3 Hz, which no float holds exactly, be asked for
        if 0 <= div <= 255 and abs(base / (1 + div) - sample_rate_hz) <= 1e-9 * sample_rate_hz:
            return int(div)
        rates = achievable_sample_rates_hz(dlpf_cfg)
        above = rates[rates > sample_rate_hz]
        below = rates[rates < sample_rate_hz]
        near = []
        if above.size:
            near.append(f"{above[-1]:.6g} Hz (SMPLRT_DIV={int(base / above[-1] - 1 + 0.5)})")
        if below.size:
            near.append(f"{below[0]:.6g} Hz (SMPLRT_DIV={int(base / below[0] - 1 + 0.5)})")
        mode = "DLPF off: 8 kHz" if base == 8000.0 else "DLPF on: 1 kHz"
        raise ConfigError(
            f"sample rate {sample_rate_hz:g} Hz is not achievable ({mode} / (1 + SMPLRT_DIV), "
            f"SMPLRT_DIV 0..255); nearest: {' or '.join(near)}"
        )

    # ------------------------------------------------------------------ reading
    def read_samples(self) -> FifoBlock:
        """Read every whole sample waiting in the FIFO.

        Returns
        -------
        FifoBlock
            The samples in SI units (gyro [rad/s] = counts / LSB-per-deg/s * pi/180; accel
            [m/s^2] = counts / LSB-per-g * g0; temp [deg C] = counts / 340 + 36.53, RM 4.18), and
            the size of a gap before them if samples were lost.

        Raises
        ------
        DeviceError
            The bus kept failing after ``max_retries`` retries.

        Notes
        -----
        A FIFO overflow (INT_STATUS FIFO_OFLOW_INT, or a full FIFO) drops the oldest *bytes*, so
        the FIFO content is no longer aligned to samples: the FIFO is reset, everything read in
        this call is discarded, and the lost samples are estimated as (host time since the last
        reset) * rate - samples read since then, which is exact within one sample (the phase of
        the chip's sample clock is unknown) plus the chip's clock error over the gap. A FIFO data
        read that fails is not retried, because the failed transfer may have consumed bytes;
        the FIFO is resynchronized the same way; the samples read before the failure are kept,
        and the gap after them is reported with the next block.
        """
        rate = self.sample_rate_hz
        count = self._read_fifo_count()
        data = bytearray()
        resync = False
        if count < FIFO_SIZE_BYTES:  # a full FIFO has overflowed: nothing in it is read
            remaining = count - count % SAMPLE_BYTES  # whole samples only
            while remaining:
                length = min(remaining, _CHUNK_BYTES)
                try:
                    chunk = self.bus.read_i2c_block_data(self.address, FIFO_R_W, length)
                except OSError as exc:
                    # consecutive failures with no good FIFO read between: a bus that cannot
                    # do block reads at all would otherwise resync forever
                    self._failed_fifo_reads += 1
                    if self._failed_fifo_reads > self.max_retries:
                        raise DeviceError(
                            f"MPU6050 at 0x{self.address:02x}: FIFO read failed "
                            f"{self._failed_fifo_reads} times in a row ({exc})"
                        ) from exc
                    self.retries += 1
                    resync = True
                    log.warning("FIFO read failed (%s); resynchronizing the FIFO", exc)
                    break
                if len(chunk) != length:
                    raise DeviceError(
                        f"MPU6050 at 0x{self.address:02x}: asked {length} FIFO bytes, got {len(chunk)}"
                    )
                self._failed_fifo_reads = 0
                data.extend(chunk)
                remaining -= length
        status = self._read_byte(INT_STATUS)
        overflow = bool(status & INT_FIFO_OFLOW) or count >= FIFO_SIZE_BYTES
        host_t_s = self.clock.monotonic()
        # a gap found by a resync follows this call's samples: it is reported with the next block
        gap, self._pending_gap = self._pending_gap, 0
        if overflow:
            # the overflow may have hit while this call was reading: keep none of it
            data = bytearray()
            self.overflows += 1
        else:
            data = data[: len(data) - len(data) % SAMPLE_BYTES]
        self._read_since_reset += len(data) // SAMPLE_BYTES
        if overflow or resync:
            if not overflow:
                self.resyncs += 1
            previous_reset_s, read = self._reset_host_t_s, self._read_since_reset
            self._reset_fifo()
            lost = max(0, round((self._reset_host_t_s - previous_reset_s) * rate) - read)
            log.warning("MPU6050 FIFO %s: about %d samples lost",
                        "overflow" if overflow else "resync", lost)
            if overflow:  # nothing of this call is kept: the gap comes before the (empty) block
                gap += lost
            else:
                self._pending_gap = lost
        return self._block(bytes(data), gap, overflow, host_t_s)

    def _block(self, data: bytes, gap: int, overflow: bool, host_t_s: float) -> FifoBlock:
        raw = np.frombuffer(data, dtype=">i2").reshape(-1, 7).astype(np.int16)
        f = raw.astype(float)
        return FifoBlock(
            gyro_rad_s=f[:, 4:7] * self._gyro_scale,
            accel_m_s2=f[:, 0:3] * self._accel_scale,
            temp_c=f[:, 3] / MPU6050_TEMP_LSB_PER_C + MPU6050_TEMP_OFFSET_C,
            raw=raw,
            gap_samples=int(gap),
            overflow=overflow,
            host_t_s=host_t_s,
        )

    def _read_fifo_count(self) -> int:
        # high byte first (docs/datasheet-mpu6050.md §6; RM 4.30); one 2-byte burst reads H then L
        hi, lo = self._retry(lambda: self.bus.read_i2c_block_data(self.address, FIFO_COUNTH, 2))
        return (hi << 8) | lo

    def _reset_fifo(self) -> None:
        # RM 4.29: FIFO_RESET acts only while USER_CTRL.FIFO_EN is 0, hence two writes
        self._write_byte(USER_CTRL, USER_CTRL_FIFO_RESET)
        self._write_byte(USER_CTRL, USER_CTRL_FIFO_EN)
        # samples are stored again from here: a sample between the two writes counts as lost
        t_s = self.clock.monotonic()
        self._read_byte(INT_STATUS)  # clear a stale overflow flag (cleared on read, RM 4.17)
        self._reset_host_t_s = t_s
        self._read_since_reset = 0

    # ------------------------------------------------------------------ bus access
    def _read_byte(self, reg: int) -> int:
        return self._retry(lambda: self.bus.read_byte_data(self.address, reg))

    def _write_byte(self, reg: int, value: int) -> None:
        self._retry(lambda: self.bus.write_byte_data(self.address, reg, value))

    def _retry(self, op: Callable[[], T]) -> T:
        for attempt in range(self.max_retries + 1):
            try:
                return op()
            except OSError as exc:
                last = exc
                if attempt < self.max_retries:
                    self.retries += 1
                    # short backoff: a glitching bus (clock stretching, EMI) recovers in ms
                    self.clock.sleep(0.001 * 2**attempt)
        raise DeviceError(
            f"I2C transfer to 0x{self.address:02x} failed {self.max_retries + 1} times: {last}"
        ) from last

    def close(self) -> None:
        """Put the chip to sleep (best effort); the bus itself is left to its owner."""
        try:
            self.bus.write_byte_data(self.address, PWR_MGMT_1, PWR_SLEEP | CLKSEL_PLL_XGYRO)
        except OSError:
            pass


def _whole(value, what: str, low: int, high: int | None, expected: str) -> int:
    """``value`` as an int in ``[low, high]``; ConfigError otherwise (also for "0x68" strings)."""
    try:
        v = operator.index(value)
    except TypeError:
        v = None
    if v is None or isinstance(value, bool) or v < low or (high is not None and v > high):
        raise ConfigError(f"{what} must be {expected}, got {value!r}")
    return v
