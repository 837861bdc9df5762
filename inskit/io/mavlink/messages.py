"""The IMU messages of MAVLink and ArduPilot DataFlash: one table for the file readers and the
live recorder.

MAVLink ids and fields are from ``common.xml``; DataFlash names from ArduPilot ``LogStructure.h``
(see ``docs/formats.md``).
"""

from __future__ import annotations

import re

__all__ = [
    "DATAFLASH_IMU_MESSAGES", "DATAFLASH_NAME_RE", "DATAFLASH_RANK", "IMU_MESSAGE_IDS",
    "LIVE_REQUESTED_IMU", "MAV_AUTOPILOT_ARDUPILOTMEGA", "MAV_AUTOPILOT_INVALID", "RADIO_SOURCE",
    "SCALED_INSTANCE", "TLOG_IMU_MESSAGES", "TLOG_RANK",
]

#: MAVLink IMU messages, in the order a default choice prefers them (best first)
TLOG_IMU_MESSAGES = ("HIGHRES_IMU", "SCALED_IMU", "RAW_IMU", "SCALED_IMU2", "SCALED_IMU3")
TLOG_RANK = {m: i for i, m in enumerate(TLOG_IMU_MESSAGES)}
#: MAVLink message id of each IMU message (common.xml)
IMU_MESSAGE_IDS = {"SCALED_IMU": 26, "RAW_IMU": 27, "HIGHRES_IMU": 105, "SCALED_IMU2": 116,
                   "SCALED_IMU3": 129}
#: IMU instance of each SCALED_IMU message (common.xml: SCALED_IMU2/3 carry IMU 2 and 3);
#: RAW_IMU and HIGHRES_IMU carry theirs in the ``id`` extension
SCALED_INSTANCE = {"SCALED_IMU": 0, "SCALED_IMU2": 1, "SCALED_IMU3": 2}
#: what the live recorder asks for with SET_MESSAGE_INTERVAL, in this order
LIVE_REQUESTED_IMU = tuple((m, IMU_MESSAGE_IDS[m]) for m in ("RAW_IMU", "SCALED_IMU", "HIGHRES_IMU"))

#: (system, component) of SiK radio status frames, which carry their own sequence
RADIO_SOURCE = (ord("3"), ord("D"))
MAV_AUTOPILOT_INVALID = 8
MAV_AUTOPILOT_ARDUPILOTMEGA = 3

#: DataFlash IMU sources, in the order a default choice prefers them; ISB_* are the ISBH/ISBD
#: batch sampler's gyro and accel
DATAFLASH_IMU_MESSAGES = ("IMU", "GYR", "ACC", "ISB_GYR", "ISB_ACC")
DATAFLASH_RANK = {m: i for i, m in enumerate(DATAFLASH_IMU_MESSAGES)}
#: a DataFlash IMU message name: IMU/GYR/ACC, optionally with the old instance digit (IMU2, GYR3)
DATAFLASH_NAME_RE = re.compile(r"(IMU|GYR|ACC)(\d?)")
