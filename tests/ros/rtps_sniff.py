"""Prints the lease duration every DDS participant on loopback announces (test helper).

Usage (inside the tests' private network namespace, as root): ``rtps_sniff.py COUNT TIMEOUT_S``.
Prints ``ready`` once it listens, then one JSON line per participant heard,
``{"guid": "<32 hex>", "lease_s": 10.0}``, and exits after COUNT participants or TIMEOUT_S.

It reads the participants' announcements (SPDP, RTPS 2.x section 8.5.3) off ``lo`` with a raw
packet socket: each is a DATA submessage from the builtin participant writer (entity id
``0x000100c2``) whose payload is a parameter list holding ``PID_PARTICIPANT_GUID`` (0x0050)
and ``PID_PARTICIPANT_LEASE_DURATION`` (0x0002, a Duration_t: int32 seconds + uint32
fraction of 2^-32 s). Nothing of teamsearch or ROS is used.
"""

from __future__ import annotations

import json
import socket
import struct
import sys
import time

ETH_P_ALL = 0x0003
SPDP_WRITER = bytes.fromhex("000100c2")
DATA = 0x15
PID_SENTINEL = 0x0001
PID_LEASE = 0x0002
PID_GUID = 0x0050


def _parameters(buf: bytes, little: bool) -> dict[int, bytes]:
    """A parameter list: pid, length, value, ... up to PID_SENTINEL."""
    out: dict[int, bytes] = {}
    fmt = "<HH" if little else ">HH"
    off = 0
    while off + 4 <= len(buf):
        pid, length = struct.unpack_from(fmt, buf, off)
        off += 4
        if pid == PID_SENTINEL:
            break
        out.setdefault(pid & 0x3FFF, buf[off:off + length])
        off += length
    return out


def announcement(payload: bytes) -> tuple[str, float] | None:
    """(participant GUID, lease duration s) of an RTPS message holding a SPDP DATA, else None."""
    if payload[:4] != b"RTPS" or len(payload) < 20:
        return None
    off = 20  # "RTPS", version, vendor id, GUID prefix
    while off + 4 <= len(payload):
        kind, flags = payload[off], payload[off + 1]
        little = bool(flags & 0x01)
        (length,) = struct.unpack_from("<H" if little else ">H", payload, off + 2)
        body = payload[off + 4:off + 4 + length] if length else payload[off + 4:]
        if kind == DATA and body[8:12] == SPDP_WRITER and flags & 0x04:
            (to_inline_qos,) = struct.unpack_from("<H" if little else ">H", body, 2)
            at = 4 + to_inline_qos
            if flags & 0x02:  # inline QoS first: skip its parameter list
                fmt = "<HH" if little else ">HH"
                while at + 4 <= len(body):
                    pid, plen = struct.unpack_from(fmt, body, at)
                    at += 4 + plen
                    if pid == PID_SENTINEL:
                        break
            scheme = body[at:at + 2]  # CDR encapsulation, big-endian: 0x0003 PL_CDR_LE
            params = _parameters(body[at + 4:], scheme == b"\x00\x03")
            lease, guid = params.get(PID_LEASE), params.get(PID_GUID)
            if lease is None or guid is None or len(lease) < 8:
                return None
            sec, frac = struct.unpack_from("<iI" if scheme == b"\x00\x03" else ">iI", lease)
            return guid[:16].hex(), sec + frac / 2**32
        if not length:
            break
        off += 4 + length
    return None


def main(argv: list[str]) -> int:
    """Entry point: ``rtps_sniff.py COUNT TIMEOUT_S``."""
    count, timeout_s = int(argv[1]), float(argv[2])
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.bind(("lo", 0))
    sock.settimeout(0.2)
    print("ready", flush=True)
    seen: set[str] = set()
    end = time.monotonic() + timeout_s
    while len(seen) < count and time.monotonic() < end:
        try:
            frame, addr = sock.recvfrom(65535)
        except TimeoutError:
            continue
        if addr[2] == socket.PACKET_OUTGOING:  # loopback shows every packet twice
            continue
        ip = frame[14:]
        if len(ip) < 28 or ip[9] != socket.IPPROTO_UDP:
            continue
        heard = announcement(ip[(ip[0] & 0x0F) * 4 + 8:])
        if heard is not None and heard[0] not in seen:
            seen.add(heard[0])
            print(json.dumps({"guid": heard[0], "lease_s": heard[1]}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
