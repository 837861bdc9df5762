"""Record a live MAVLink connection (UDP, TCP or serial) to a standard telemetry log (.tlog).

The .tlog layout is the one pymavlink's ``mavfile.logfile`` writes and every ground station reads:
each MAVLink frame exactly as received, prefixed with an 8-byte big-endian time stamp in
microseconds since the UNIX epoch (pymavlink ``mavutil.mavfile.recv_msg``; the two low bits, which
pymavlink reads back as a link id, are cleared as it does).

The vehicle is asked for its IMU messages (RAW_IMU 27, SCALED_IMU 26, HIGHRES_IMU 105: MAVLink
``common.xml``, docs/mavlink.md) with MAV_CMD_SET_MESSAGE_INTERVAL (511), falling back to
the older REQUEST_DATA_STREAM (MAV_DATA_STREAM_RAW_SENSORS) when no COMMAND_ACK accepts it.
"""

from __future__ import annotations

import logging
import os
import struct
import time
from typing import Any

from .._interrupt import StopRequest
from ...errors import ConfigError, DeviceError, DeviceTimeoutError, MissingFileError
from ...progress import ProgressCallback, report
from ...limits import RATE_HZ
from ..recording import MAX_DURATION_S, RecordSummary
from .link import LinkClosed as _LinkClosed  # noqa: F401 (tests raise it by this name)
from .link import open_link as _open
from .messages import LIVE_REQUESTED_IMU, RADIO_SOURCE, TLOG_IMU_MESSAGES

__all__ = ["record_mavlink"]

_log = logging.getLogger(__name__)

_ACK_WAIT_S = 0.5  # per attempt; the MAVLink command protocol retries an unanswered command
_ACK_ATTEMPTS = 2
_FLUSH_PERIOD_S = 0.5  # the brief asks for at least once a second
_PROGRESS_PERIOD_S = 1.0
_GCS_HEARTBEAT_PERIOD_S = 1.0
_DATA_STREAM_RETRY_S = 1.0  # REQUEST_DATA_STREAM has no ACK: repeat it while no IMU data comes
_DATA_STREAM_ATTEMPTS = 3
_SELECT_MAX_S = 0.05


class _TlogWriter:
    """Appends timestamped frames; keeps the file on a frame boundary whatever interrupts it.

    Frames go into an in-memory bytearray (one C-level ``extend`` per frame, so a
    KeyboardInterrupt never lands inside a record) and reach the unbuffered file in
    :meth:`flush`. ``_state`` pairs that buffer with the file offset of its first byte and is
    replaced in one assignment, so on close the real file offset tells how much of the buffer a
    write interrupted before its bookkeeping had already stored.
    """

    def __init__(self, path: str) -> None:
        directory = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(directory):  # said as the CSV writer says it, not as errno does
            why = "is a file, not a directory" if os.path.exists(directory) else "does not exist"
            raise MissingFileError(f"cannot create the tlog {path}: directory {directory} {why}")
        try:
            self._f = open(path, "wb", buffering=0)  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise MissingFileError(f"cannot create the tlog {path}: "
                                   f"{exc.strerror or exc}") from None
        self.path = path
        self._state: tuple[int, bytearray] = (0, bytearray())

    def add(self, buf: bytes | bytearray, t_unix_s: float) -> None:
        self._state[1].extend(struct.pack(">Q", int(t_unix_s * 1.0e6) & ~3) + bytes(buf))

    def flush(self) -> None:
        start, pending = self._state
        while pending:
            try:
                n = self._f.write(pending) or 0
            except OSError as exc:  # disk full, file system gone
                raise DeviceError(f"cannot write the tlog {self.path}: "
                                  f"{exc.strerror or exc}") from None
            start, pending = start + n, pending[n:]
            self._state = (start, pending)

    def close(self) -> None:
        if self._f.closed:
            return
        try:
            start, pending = self._state
            done = self._f.tell() - start
            if done > 0:
                self._state = (start + done, pending[done:])
            self.flush()
        finally:
            self._f.close()


def _frame_header(buf: bytes | bytearray) -> tuple[int, int, int] | None:
    """(seq, system, component) read from the frame's own header (MAVLink v1 or v2 layout)."""
    if len(buf) >= 7 and buf[0] == 0xFD:
        return buf[4], buf[5], buf[6]
    if len(buf) >= 6 and buf[0] == 0xFE:
        return buf[2], buf[3], buf[4]
    return None


class _Meter:
    """Progress about once a second: rates over the last interval."""

    def __init__(self, t_open: float) -> None:
        self.t_open = t_open
        self.t_last = t_open - 10.0
        self.frames = self.imu = 0

    def due(self, now: float) -> bool:
        return now - self.t_last >= _PROGRESS_PERIOD_S

    def emit(self, rec: "_Recorder", now: float, duration_s: float | None,
             progress: ProgressCallback) -> None:
        dt = now - self.t_last if self.t_last > self.t_open else now - self.t_open
        n_imu = sum(rec.imu.values())
        recorded_s = 0.0 if rec.t_heartbeat is None else now - rec.t_heartbeat
        report(progress, recorded_s, duration_s, "s", "recording", elapsed_s=now - self.t_open,
               frames=rec.frames, rate_hz=(rec.frames - self.frames) / max(dt, 1e-9),
               imu_rate_hz=(n_imu - self.imu) / max(dt, 1e-9), samples=n_imu, lost=rec.lost,
               corrupted=rec.corrupted)
        self.frames, self.imu, self.t_last = rec.frames, n_imu, now


class _Recorder:
    """The receive loop's state: counters, the stream-request state machine, timers."""

    def __init__(self, conn: Any, writer: _TlogWriter, imu_rate_hz: float) -> None:
        self.conn = conn
        self.writer = writer
        self.imu_rate_hz = imu_rate_hz
        self.frames = 0
        self.corrupted = 0
        self.lost = 0
        self.imu: dict[str, int] = {}
        self.last_seq: dict[tuple[int, int], int] = {}
        self.target: tuple[int, int] | None = None
        # stream request state
        self.phase = "wait_heartbeat"  # -> "interval" -> "done" | "data_stream" -> "done"
        self.todo = list(LIVE_REQUESTED_IMU)
        self.attempt = 0
        self.sent_at = 0.0
        self.answers: list[tuple[str, str]] = []
        self.any_ack = False
        self.ds_sent = 0
        self.interval_us = max(1, int(round(1.0e6 / imu_rate_hz)))  # 0 would mean 'default'
        self.t_heartbeat: float | None = None  # monotonic time of the vehicle's first heartbeat
        self.stop: StopRequest | None = None  # set by record_mavlink: a signal asked to stop

    # -- receiving ------------------------------------------------------------------------
    def on_message(self, msg: Any, now_unix_s: float) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            self.corrupted += 1
            return
        buf = msg.get_msgbuf()
        self.writer.add(buf, now_unix_s)
        self.frames += 1
        hdr = _frame_header(buf)
        if hdr is not None and hdr[1:] != RADIO_SOURCE:
            seq, key = hdr[0], hdr[1:]
            if key in self.last_seq:
                self.lost += (seq - self.last_seq[key] - 1) % 256
            self.last_seq[key] = seq
        if mtype in TLOG_IMU_MESSAGES:  # counted in RecordSummary.imu_messages
            self.imu[mtype] = self.imu.get(mtype, 0) + 1
        elif mtype == "HEARTBEAT" and self.target is None:
            if self.conn.probably_vehicle_heartbeat(msg):
                self.target = (msg.get_srcSystem(), msg.get_srcComponent())
        elif mtype == "COMMAND_ACK" and self.phase == "interval" and self._from_target(msg):
            from pymavlink import mavutil

            # attempt == 0: nothing outstanding (e.g. a second ACK for a retried command)
            if msg.command == mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL and self.attempt:
                self.any_ack = True
                result = mavutil.mavlink.enums["MAV_RESULT"].get(msg.result)
                self.answers.append((self.todo.pop(0)[0],
                                     result.name if result else f"result {msg.result}"))
                self.attempt = 0

    def _from_target(self, msg: Any) -> bool:
        return self.target == (msg.get_srcSystem(), msg.get_srcComponent())

    # -- asking for the IMU stream ----------------------------------------------------------
    def step_request(self, now: float) -> None:
        """Advance the stream request: one SET_MESSAGE_INTERVAL at a time, then fallback."""
        from pymavlink import mavutil

        mav = mavutil.mavlink
        if self.phase == "interval":
            if self.attempt and now - self.sent_at < _ACK_WAIT_S:
                return
            if self.todo and self.attempt >= _ACK_ATTEMPTS:
                if not self.any_ack:  # the vehicle does not speak the command at all
                    self.phase = "data_stream"
                else:
                    self.answers.append((self.todo.pop(0)[0], "no COMMAND_ACK"))
                    self.attempt = 0
            if self.phase == "interval" and self.todo:
                self.conn.mav.command_long_send(
                    self.target[0], self.target[1], mav.MAV_CMD_SET_MESSAGE_INTERVAL,
                    self.attempt, self.todo[0][1], self.interval_us, 0, 0, 0, 0, 0)
                self.attempt += 1
                self.sent_at = now
            elif self.phase == "interval":
                accepted = [n for n, r in self.answers if r == "MAV_RESULT_ACCEPTED"]
                self.phase = "done" if accepted else "data_stream"
        if self.phase == "data_stream":
            # Sent at least once even if IMU data already flows (it sets the rate); repeated
            # only while none arrives, as the message has no acknowledgement.
            if self.ds_sent and (self.imu or self.ds_sent >= _DATA_STREAM_ATTEMPTS):
                self.phase = "done"
            elif not self.ds_sent or now - self.sent_at >= _DATA_STREAM_RETRY_S:
                self.conn.mav.request_data_stream_send(
                    self.target[0], self.target[1], mav.MAV_DATA_STREAM_RAW_SENSORS,
                    max(1, min(65535, int(round(self.imu_rate_hz)))), 1)
                self.ds_sent += 1
                self.sent_at = now

    # -- the receive loop -------------------------------------------------------------------
    def run(self, connect: str, duration_s: float | None, heartbeat_timeout_s: float,
            progress: ProgressCallback | None) -> None:
        """Receive until the duration is over or the link closes; KeyboardInterrupt and
        DeviceTimeoutError (no heartbeat) propagate."""
        from pymavlink import mavutil

        t_open = time.monotonic()
        t_flush = t_gcs_hb = t_open - 10.0
        meter = _Meter(t_open)
        while True:
            if self.stop is not None and self.stop.requested:
                raise KeyboardInterrupt  # the frame in hand is written and counted: stop here
            now = time.monotonic()
            if now - t_gcs_hb >= _GCS_HEARTBEAT_PERIOD_S:
                # Some autopilots (PX4) only stream to a link that shows a GCS heartbeat.
                self.conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS,
                                             mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                t_gcs_hb = now
            if self.target is None:
                if now - t_open >= heartbeat_timeout_s:
                    raise DeviceTimeoutError(
                        f"no MAVLink heartbeat on {connect} within {heartbeat_timeout_s:g} s "
                        f"(is the vehicle sending to this address/port, at this baud rate?)")
            else:
                if self.t_heartbeat is None:
                    self.t_heartbeat = now
                    self.phase = "interval"
                self.step_request(now)
                if duration_s is not None and now - self.t_heartbeat >= duration_s:
                    return
            if now - t_flush >= _FLUSH_PERIOD_S:
                self.writer.flush()
                t_flush = now
            if progress is not None and meter.due(now):
                meter.emit(self, now, duration_s, progress)
            if not self._receive(connect):
                return

    def _receive(self, connect: str) -> bool:
        """One message (or a short wait for one); False when the link is gone."""
        try:
            msg = self.conn.recv_msg()
        except _LinkClosed:
            if self.target is None:  # no heartbeat ever: a failed connection, as on UDP
                raise DeviceTimeoutError(f"MAVLink connection {connect} closed by the other side "
                                         "before any vehicle heartbeat; nothing recorded") from None
            _log.warning("MAVLink connection %s closed by the other side; stopping", connect)
            return False
        except OSError as exc:  # serial unplugged, socket reset
            _log.warning("MAVLink connection %s failed (%s); stopping", connect, exc)
            return False
        if msg is None:
            self.conn.select(_SELECT_MAX_S)
        else:
            self.on_message(msg, time.time())
        return True

    def summary(self, out: str, t_end: float, interrupted: bool) -> RecordSummary:
        return RecordSummary(
            out_path=out, source="mavlink", frames=self.frames, imu_messages=dict(self.imu),
            samples=sum(self.imu.values()), lost=self.lost, corrupted=self.corrupted,
            duration_s=0.0 if self.t_heartbeat is None else max(0.0, t_end - self.t_heartbeat),
            interrupted=interrupted, stream_request=self.describe_request())

    def describe_request(self) -> str:
        if self.target is None:
            return "no answer: no vehicle heartbeat, nothing requested"
        to = f"to {self.target[0]}/{self.target[1]}"
        answers = "; ".join(f"{n}: {r}" for n, r in self.answers) or "no COMMAND_ACK"
        asked = (f"MAV_CMD_SET_MESSAGE_INTERVAL {self.interval_us} us "
                 f"({self.imu_rate_hz:g} Hz) {to}: {answers}")
        if self.ds_sent == 0:
            return asked
        text = (f"REQUEST_DATA_STREAM fallback: MAV_DATA_STREAM_RAW_SENSORS at "
                f"{max(1, int(round(self.imu_rate_hz)))} Hz {to}, sent {self.ds_sent}x "
                f"(after {asked})")
        return text if self.imu else "no answer: no IMU message received; " + text


def record_mavlink(connect: str, out_path: str | os.PathLike[str], *, baud: int = 57600,
                   duration_s: float | None = None, imu_rate_hz: float = 200.0,
                   heartbeat_timeout_s: float = 10.0,
                   progress: ProgressCallback | None = None) -> RecordSummary:
    """Record every MAVLink frame of a live connection to a .tlog, asking for the IMU stream.

    Parameters
    ----------
    connect : str
        pymavlink connection string: ``udpin:0.0.0.0:14550``, ``tcp:HOST:PORT``,
        ``tcpin:HOST:PORT`` or a serial device such as ``/dev/ttyUSB0``.
    out_path : str or path
        The .tlog to write (overwritten). Each frame is stored exactly as received, after an
        8-byte big-endian UNIX time stamp in microseconds (pymavlink's tlog format). The file is
        written incrementally and flushed at least every 0.5 s.
    baud : int
        Serial baud rate [bit/s]; ignored for network connections.
    duration_s : float or None
        Recording time after the first vehicle heartbeat [s]; None records until Ctrl-C/SIGTERM.
    imu_rate_hz : float
        Rate asked for RAW_IMU, SCALED_IMU and HIGHRES_IMU [Hz]: MAV_CMD_SET_MESSAGE_INTERVAL
        with interval 1e6 / imu_rate_hz us, or REQUEST_DATA_STREAM (RAW_SENSORS) at that rate,
        rounded to whole Hz, when no COMMAND_ACK accepts the command within about a second.
    heartbeat_timeout_s : float
        How long to wait for the vehicle's first HEARTBEAT [s].
    progress : callable(Progress), optional
        Called about once a second with an :class:`inskit.progress.Progress`: ``done`` seconds
        recorded since the first heartbeat, ``total`` = ``duration_s`` (None when open-ended),
        unit ``"s"``; ``detail`` has ``elapsed_s`` (since the link opened), ``frames``,
        ``rate_hz`` (frames/s in the last interval), ``imu_rate_hz`` (IMU messages/s in the
        last interval), ``samples`` (IMU messages), ``lost``, ``corrupted``.

    Returns
    -------
    RecordSummary
        ``source="mavlink"``. Also returned, with ``interrupted=True``, after a
        KeyboardInterrupt (Ctrl-C, or SIGTERM turned into one by the caller); the file then
        holds every frame received before it.

    Raises
    ------
    DeviceTimeoutError
        No vehicle heartbeat within ``heartbeat_timeout_s``.
    DeviceError
        The connection cannot be opened (missing serial port, refused TCP connection...).
    ConfigError
        A rate, duration or timeout that is not a positive number, or a bad connection string.
    """
    # SIGINT/SIGTERM only set a flag while recording: the frame in hand is written and counted
    with StopRequest() as stop:
        return _record(stop, connect, out_path, baud, duration_s, imu_rate_hz,
                       heartbeat_timeout_s, progress)


def _record(stop: StopRequest, connect, out_path, baud, duration_s, imu_rate_hz,
            heartbeat_timeout_s, progress) -> RecordSummary:
    for name, value in (("imu_rate_hz", imu_rate_hz), ("heartbeat_timeout_s", heartbeat_timeout_s),
                        ("duration_s", 1.0 if duration_s is None else duration_s)):
        top = RATE_HZ[1] if name == "imu_rate_hz" else MAX_DURATION_S
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 < value <= top):
            unit = "Hz" if name == "imu_rate_hz" else "seconds"
            raise ConfigError(f"{name} must be a positive number of {unit} up to {top:.0f}, got {value!r}")
    out = os.fspath(out_path)
    try:
        conn = _open(connect, baud)
    except KeyboardInterrupt:
        return _nothing_recorded(out)
    interrupted = no_heartbeat = False
    rec: _Recorder | None = None
    writer: _TlogWriter | None = None
    t_end = time.monotonic()
    try:
        writer = _TlogWriter(out)
        rec = _Recorder(conn, writer, float(imu_rate_hz))
        rec.stop = stop
        rec.run(connect, duration_s, heartbeat_timeout_s, progress)
    except KeyboardInterrupt:
        interrupted = True
    except DeviceTimeoutError:
        no_heartbeat = True
        raise
    finally:
        t_end = time.monotonic()
        try:
            if writer is not None:
                writer.close()
                if (no_heartbeat or interrupted or stop.requested) and rec is not None \
                        and rec.frames == 0:
                    os.remove(out)  # no empty log behind a silent link, timed out or interrupted
        finally:
            conn.close()
    interrupted = interrupted or stop.requested
    if rec is None or writer is None:  # interrupted before the file existed
        return _nothing_recorded(out, interrupted)
    return rec.summary(out, t_end, interrupted)


def _nothing_recorded(out: str, interrupted: bool = True) -> RecordSummary:
    return RecordSummary(out_path=out, source="mavlink", interrupted=interrupted,
                         stream_request="no answer: interrupted before any request")
