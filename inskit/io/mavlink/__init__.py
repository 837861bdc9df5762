"""MAVLink and ArduPilot DataFlash: telemetry logs (:mod:`.tlog`, fast path :mod:`.tlog_fast`),
DataFlash logs (:mod:`.dataflash`, fast path :mod:`.dataflash_fast`), the live recorder
(:mod:`.live`), and the one table of IMU messages they share (:mod:`.messages`)."""

from .dataflash import read_dataflash
from .files import list_imu_sources, read_mavlink_log
from .live import record_mavlink
from .sources import ImuSource
from .tlog import read_tlog

__all__ = ["ImuSource", "list_imu_sources", "read_dataflash", "read_mavlink_log", "read_tlog",
           "record_mavlink"]
