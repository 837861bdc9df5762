"""Opening a live MAVLink link (UDP, TCP or a serial port) with pymavlink, for the recorder in
:mod:`inskit.io.mavlink.live`: every failure to open becomes one DeviceError/ConfigError line, and
a link the other side closes raises :class:`LinkClosed` instead of being read forever."""

from __future__ import annotations

import os
import socket
from typing import Any

from ...errors import ConfigError, DeviceError

__all__ = ["LinkClosed", "open_link"]

_PREFIXES = ("tcp:", "tcpin:", "udp:", "udpin:", "udpout:", "udpbcast:", "uds:", "unix:",
             "mcast:", "ws:", "wss:", "wsserver:")


def _has_prefix(connect: str) -> bool:
    return connect.startswith(_PREFIXES)


def _is_serial(connect: str) -> bool:
    return not _has_prefix(connect) and ":" not in connect


def open_link(connect: str, baud: int) -> Any:
    """Open the connection with pymavlink; every failure becomes one DeviceError line."""
    from pymavlink import mavutil

    if _is_serial(connect):
        device = connect.split(",")[0]
        if not os.path.exists(device):
            raise DeviceError(f"serial port {device} does not exist (check the cable and the "
                              f"device name, e.g. /dev/ttyUSB0 or /dev/ttyACM0)")
        if os.path.isfile(device):
            raise ConfigError(f"{device} is a file, not a connection; read logs with "
                              f"'inskit characterize', record from udpin:/tcp:/a serial port")
        try:
            import serial  # noqa: F401  (pymavlink imports it inside mavserial)
        except ImportError:
            raise DeviceError(f"recording from serial port {device} needs pyserial: "
                              f"pip install pyserial") from None
    try:
        # retries=0: one connection attempt (pymavlink prints and sleeps between retries).
        conn = mavutil.mavlink_connection(connect, baud=baud, retries=0, autoreconnect=False)
    except ValueError as exc:
        raise ConfigError(f"bad connection string {connect!r}: {exc} (use udpin:HOST:PORT, "
                          f"tcp:HOST:PORT, tcpin:HOST:PORT or a serial device)") from None
    except Exception as exc:  # serial.SerialException, socket errors, bad host names
        reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise DeviceError(f"cannot open MAVLink connection {connect}: {reason}") from None

    if connect.startswith(("udpin:", "udp:")) or (":" in connect and not _has_prefix(connect)):
        # A bigger receive buffer rides out scheduling stalls at 100s of frames/s; the kernel
        # caps it at net.core.rmem_max, which is fine.
        try:
            conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        except (AttributeError, OSError):
            pass

    def _closed(*_args: Any) -> None:
        raise LinkClosed

    # pymavlink's TCP classes print and go on reading an EOF socket forever; stop instead.
    conn.handle_eof = _closed
    conn.handle_disconnect = _closed
    return conn


class LinkClosed(Exception):
    """The other side closed the link (TCP EOF, a vanished serial device): stop recording."""
