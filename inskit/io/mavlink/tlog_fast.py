"""Vectorized reader of clean MAVLink telemetry logs (.tlog).

A .tlog is a sequence of records: an 8-byte big-endian time stamp [us] followed by one MAVLink
frame exactly as received (``mavutil`` logs). A v1 frame is ``0xFE len seq sys comp msgid
payload crc16``; a v2 frame is ``0xFD len incompat compat seq sys comp msgid[3] payload crc16``
plus a 13-byte signature when ``incompat & 1``. The CRC is X.25 (CRC-16/MCRF4XX) over the frame
after the magic byte, followed by the message's CRC_EXTRA byte (MAVLink protocol; pymavlink
``x25crc``).

The record chain from offset 0 is found with numpy (candidates are the offsets ``p`` whose byte
``p + 8`` is a magic byte; each points to ``p + record length``), every frame's CRC is checked
column by column for all frames of one length at once, and payloads are decoded with a numpy
structured dtype built from pymavlink's own message classes (wire order, zero-padding of
truncated v2 payloads as pymavlink does). Values are bitwise those pymavlink gives.

This fast path takes only CLEAN logs: if the chain does not run from the first byte to the end of
the file (a cut last record excepted) or any frame of a known message fails its CRC or length
check, :func:`scan_tlog_fast` returns None and the caller falls back to pymavlink's own
resynchronising parser, so damaged files are handled exactly as pymavlink handles them.
"""

from __future__ import annotations

import numpy as np

from .messages import IMU_MESSAGE_IDS, MAV_AUTOPILOT_INVALID, RADIO_SOURCE, SCALED_INSTANCE

__all__ = ["TlogArrays", "crc_x25", "read_clean_tlog", "scan_tlog_fast", "tlog_contents"]

MAGIC_V1 = 0xFE
MAGIC_V2 = 0xFD
_STAMP = 8


def crc_x25(cols: np.ndarray, extra: np.ndarray | int) -> np.ndarray:
    """CRC-16/MCRF4XX (MAVLink's X.25) of each row of ``cols`` (uint8, (n, L)), then ``extra``."""
    crc = np.full(cols.shape[0], 0xFFFF, dtype=np.uint32)

    def step(crc, byte):
        tmp = (byte.astype(np.uint32) ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        return ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF

    for j in range(cols.shape[1]):
        crc = step(crc, cols[:, j])
    return step(crc, np.broadcast_to(np.asarray(extra, dtype=np.uint32), crc.shape))


class TlogArrays:
    """Header fields of every record of a clean tlog, and decoders for its payloads."""

    def __init__(self, b, pos, frame_len, magic, msgid, seq, sysid, compid, hdr_len, plen):
        self.b, self.pos, self.frame_len, self.magic = b, pos, frame_len, magic
        self.msgid, self.seq, self.sysid, self.compid = msgid, seq, sysid, compid
        self.hdr_len, self.plen = hdr_len, plen
        # pymavlink: tusec * 1.0e-6, the same IEEE operation on the same integer
        st = pos[:, None] + np.arange(_STAMP)
        self.host_us = b[st].astype(">u1").view(">u8").reshape(-1) if len(pos) else np.zeros(0, ">u8")
        self.host_t_s = self.host_us.astype(np.uint64).astype(np.float64) * 1.0e-6

    def decode(self, msg_cls, mask: np.ndarray) -> dict:
        """Field arrays of the records selected by ``mask`` (all of pymavlink class ``msg_cls``)."""
        fmt = msg_cls.unpacker.format
        fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
        chars = fmt.lstrip("<")
        names = list(msg_cls.ordered_fieldnames)
        if any(c.isdigit() for c in chars) or len(chars) != len(names):
            raise ValueError(f"{msg_cls.msgname}: arrays are not decoded by the fast path")
        dt = np.dtype([(n, c if c in "bB" else "S1" if c == "c" else "<" + c)
                       for n, c in zip(names, chars)])
        size = msg_cls.unpacker.size
        idx = np.flatnonzero(mask)
        start = self.pos[idx] + _STAMP + self.hdr_len[idx]
        ln = np.minimum(self.plen[idx], size)
        cols = np.arange(size)
        take = cols[None, :] < ln[:, None]  # v2 drops trailing zero bytes: pad them back
        src = np.where(take, start[:, None] + cols[None, :], 0)
        raw = np.where(take, self.b[src], 0).astype(np.uint8)
        rec = np.ascontiguousarray(raw).view(dt).reshape(-1)
        return {n: rec[n] for n in names}


def _chain(cand: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Indices into cand of the chain from cand[0] == 0 following cand[i] + step[i]."""
    m = cand.shape[0]
    nxt = np.searchsorted(cand, cand + step)
    exact = (nxt < m) & (cand[np.minimum(nxt, m - 1)] == cand + step)
    jump = np.append(np.where(exact, nxt, m), m)
    path = np.array([0], dtype=np.int64)
    while path[-1] != m:
        path = np.concatenate([path, jump[path]])
        jump = jump[jump]
    return path[path < m]


def scan_tlog_fast(buf, mavlink_module):
    """Index a clean tlog; None when it is not clean (the caller then uses pymavlink).

    Parameters
    ----------
    buf : bytes or mmap
    mavlink_module : module
        A pymavlink v2.0 dialect (``pymavlink.dialects.v20.ardupilotmega``) for CRC_EXTRA and
        message layouts.

    Returns
    -------
    (TlogArrays, truncated) or None
    """
    b = np.frombuffer(buf, dtype=np.uint8)
    n = b.shape[0]
    if n < _STAMP + 8:
        return None
    mag = b[_STAMP:]
    cand = np.flatnonzero((mag[:-1] == MAGIC_V1) | (mag[:-1] == MAGIC_V2)).astype(np.int64)
    cand = cand[cand + _STAMP + 3 < n]
    if cand.size == 0 or cand[0] != 0:
        return None
    magic = b[cand + _STAMP]
    plen = b[cand + _STAMP + 1].astype(np.int64)
    v2 = magic == MAGIC_V2
    incompat = np.where(v2, b[cand + _STAMP + 2], 0)
    hdr = np.where(v2, 10, 6)
    flen = hdr + plen + 2 + np.where(v2 & (incompat & 1 == 1), 13, 0)
    path = _chain(cand, _STAMP + flen)
    ends = cand[path] + _STAMP + flen[path]
    truncated = bool(ends[-1] > n)
    if truncated:
        path = path[:-1]  # its predecessor led exactly to it, so the rest is a clean chain
        if path.size == 0:
            return None
    elif ends[-1] != n:
        return None  # the chain broke before the end: damaged, let pymavlink resynchronise
    pos, magic, plen, hdr, flen, v2 = cand[path], magic[path], plen[path], hdr[path], flen[path], v2[path]
    f0 = pos + _STAMP

    def hb(k):
        return b[f0 + k].astype(np.int64)

    seq = np.where(v2, hb(4), hb(2))
    sysid = np.where(v2, hb(5), hb(3))
    compid = np.where(v2, hb(6), hb(4))
    msgid = np.where(v2, hb(7) | (hb(8) << 8) | (hb(9) << 16), hb(5))
    arr = TlogArrays(b, pos, flen, magic, msgid, seq, sysid, compid, hdr, plen)
    if not _crc_ok(b, arr, mavlink_module):
        return None
    return arr, truncated


def _crc_ok(b, arr: TlogArrays, mod) -> bool:
    """Every frame of a known message type has the right CRC (pymavlink does not check the
    CRC of message ids it does not know either)."""
    ids = np.unique(arr.msgid)
    known_ids = np.array([i for i in ids if int(i) in mod.mavlink_map], dtype=np.int64)
    if known_ids.size == 0:
        return True
    extras = np.array([mod.mavlink_map[int(i)].crc_extra for i in known_ids], dtype=np.uint32)
    is_known = np.isin(arr.msgid, known_ids)
    crc_len = arr.hdr_len - 1 + arr.plen  # bytes after the magic, up to the CRC
    for L in np.unique(crc_len[is_known]):
        sel = np.flatnonzero((crc_len == L) & is_known)
        f1 = arr.pos[sel] + _STAMP + 1
        cols = b[f1[:, None] + np.arange(L)]
        extra = extras[np.searchsorted(known_ids, arr.msgid[sel])]
        got = crc_x25(cols, extra)
        cpos = f1 + L
        want = b[cpos].astype(np.uint32) | (b[cpos + 1].astype(np.uint32) << 8)
        if not np.array_equal(got, want):
            return False
    return True




def tlog_contents(arr: TlogArrays, mod):
    """What the readers need from a clean tlog, as pymavlink would report it.

    Returns
    -------
    rows : dict
        (message, instance, system, component) -> dict ``t`` (int64 time field), ``v``
        (float64 (n, 7): xacc, yacc, zacc, xgyro, ygyro, zgyro, temperature), ``host`` [s].
    autopilot : dict
        system -> autopilot of its first HEARTBEAT that is not MAV_AUTOPILOT_INVALID.
    loss : dict
        (system, component) -> messages lost by sequence number (uint8 wrap), known ids only.
    counts : dict
        message name -> count.
    """
    known = np.isin(arr.msgid, np.array(list(mod.mavlink_map), dtype=np.int64))
    counts = {}
    for i in np.unique(arr.msgid):
        name = mod.mavlink_map[int(i)].msgname if int(i) in mod.mavlink_map else f"UNKNOWN_{int(i)}"
        counts[name] = int(np.count_nonzero(arr.msgid == i))
    loss = {}
    src = arr.sysid * 256 + arr.compid
    counted = known & (src != RADIO_SOURCE[0] * 256 + RADIO_SOURCE[1])
    for s in np.unique(src[counted]):
        q = arr.seq[counted & (src == s)]
        loss[(int(s) // 256, int(s) % 256)] = int(np.sum((np.diff(q) - 1) % 256))
    autopilot = {}
    hb = arr.msgid == 0
    if hb.any():
        f = arr.decode(mod.MAVLink_heartbeat_message, hb)
        for sysid, ap in zip(arr.sysid[hb], f["autopilot"]):
            if int(ap) != MAV_AUTOPILOT_INVALID:
                autopilot.setdefault(int(sysid), int(ap))
    rows = {}
    for name, mid in IMU_MESSAGE_IDS.items():
        sel = arr.msgid == mid
        if not sel.any():
            continue
        cls = mod.mavlink_map[mid]
        f = arr.decode(cls, sel)
        if name in SCALED_INSTANCE:
            t = f["time_boot_ms"].astype(np.int64)
            inst = np.full(t.shape, SCALED_INSTANCE[name])
        else:
            t = f["time_usec"].astype(np.int64)
            inst = f["id"].astype(np.int64)
        v = np.column_stack([f[k].astype(np.float64) for k in
                             ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "temperature")])
        host = arr.host_t_s[sel]
        key_sys, key_comp = arr.sysid[sel], arr.compid[sel]
        keys = np.stack([inst, key_sys, key_comp], axis=1)
        for k in np.unique(keys, axis=0):
            m = np.all(keys == k, axis=1)
            rows[(name, int(k[0]), int(k[1]), int(k[2]))] = {"t": t[m], "v": v[m], "host": host[m]}
    return rows, autopilot, loss, counts


def read_clean_tlog(path: str):
    """(rows, autopilot, loss, counts, truncated) of a clean tlog file (see :func:`tlog_contents`),
    or None when the file is empty or damaged and must go through pymavlink."""
    import mmap
    import os

    from pymavlink.dialects.v20 import ardupilotmega as mav2

    if os.path.getsize(path) == 0:
        return None
    with open(path, "rb") as f:
        buf = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    res = scan_tlog_fast(buf, mav2)
    if res is None:
        return None
    arr, truncated = res
    return (*tlog_contents(arr, mav2), truncated)
