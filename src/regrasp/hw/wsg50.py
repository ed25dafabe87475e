"""A driver for the Weiss Robotics WSG-50 gripper over its binary TCP command interface.

The byte protocol, as Weiss Robotics' own C driver implements it (``msg.c``, ``cmd.c``,
``checksum.c``, shipped in the ROS package ``wsg_50``): a message is the preamble
``AA AA AA``, a one-byte command id, the payload length (2 bytes, little-endian), the payload
and a CRC-16 (2 bytes, little-endian). The CRC runs over everything before it, starting at
0xFFFF, with the table of the CCITT polynomial 0x1021 applied low byte first
(``crc = T[(crc ^ byte) & 0xFF] ^ (crc >> 8)``; the vendor notes it is *not* the CCITT
standard's); over a whole message including its CRC it comes out 0. A response repeats the
command id and starts its payload with a 2-byte status code (0: success); a command that
takes time (homing, moving, grasping, releasing) is first answered with E_CMD_PENDING (26),
then with its result. Floats are IEEE-754 single precision, little-endian.

What the learned policy needs: home, move (preposition), set the grasping force limit, grasp
(closes until the force limit holds the part), release, and read width, force and grasping
state. Values outside the WSG-50-110's limits (stroke 0-110 mm, speed 5-420 mm/s, force
5-80 N; ../shared/reference/README.md) are refused before anything is sent.
"""

from __future__ import annotations

import math
import socket
import struct
import time
from dataclasses import dataclass
from typing import Protocol

from regrasp.errors import RegraspError

PREAMBLE = b"\xaa\xaa\xaa"
DEFAULT_PORT = 1000  # the WSG-50's factory TCP port
PREAMBLE_CRC = 0x50F5  # the CRC over the preamble alone (a constant in the vendor's msg.c)
E_SUCCESS, E_CMD_PENDING = 0, 26
STATUS_NAMES = (
    "E_SUCCESS",
    "E_NOT_AVAILABLE",
    "E_NO_SENSOR",
    "E_NOT_INITIALIZED",
    "E_ALREADY_RUNNING",
    "E_FEATURE_NOT_SUPPORTED",
    "E_INCONSISTENT_DATA",
    "E_TIMEOUT",
    "E_READ_ERROR",
    "E_WRITE_ERROR",
    "E_INSUFFICIENT_RESOURCES",
    "E_CHECKSUM_ERROR",
    "E_NO_PARAM_EXPECTED",
    "E_NOT_ENOUGH_PARAMS",
    "E_CMD_UNKNOWN",
    "E_CMD_FORMAT_ERROR",
    "E_ACCESS_DENIED",
    "E_ALREADY_OPEN",
    "E_CMD_FAILED",
    "E_CMD_ABORTED",
    "E_INVALID_HANDLE",
    "E_NOT_FOUND",
    "E_NOT_OPEN",
    "E_IO_ERROR",
    "E_INVALID_PARAMETER",
    "E_INDEX_OUT_OF_BOUNDS",
    "E_CMD_PENDING",
    "E_OVERRUN",
    "E_RANGE_ERROR",
    "E_AXIS_BLOCKED",
    "E_FILE_EXISTS",
)
# Command ids (the vendor driver's functions.cpp and cmd.c).
DISCONNECT, HOMING, MOVE, STOP, ACK_FAULT, GRASP, RELEASE = 0x07, 0x20, 0x21, 0x22, 0x24, 0x25, 0x26
SET_FORCE_LIMIT, GRASPING_STATE, GET_WIDTH, GET_FORCE = 0x32, 0x41, 0x43, 0x45
COMMAND_NAMES = {
    DISCONNECT: "disconnect",
    HOMING: "homing",
    MOVE: "move",
    STOP: "stop",
    ACK_FAULT: "ack_fault",
    GRASP: "grasp",
    RELEASE: "release",
    SET_FORCE_LIMIT: "set_force_limit",
    GRASPING_STATE: "grasping_state",
    GET_WIDTH: "get_width",
    GET_FORCE: "get_force",
}
GRASPING_STATES = (
    "idle",
    "grasping",
    "no part found",
    "part lost",
    "holding",
    "releasing",
    "positioning",
    "error",
)
HOLDING = "holding"
# WSG-50-110 limits (ipa325_wsg50 WSG50Controller.cpp; ../shared/reference/README.md).
STROKE_MM, SPEED_MM_S, FORCE_N = (0.0, 110.0), (5.0, 420.0), (5.0, 80.0)
NO_AUTO_UPDATE = b"\x00\x00\x00"  # value queries: no periodic updates, answer once


def _crc_table() -> tuple[int, ...]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
        table.append(crc & 0xFFFF)
    return tuple(table)


CRC_TABLE = _crc_table()


def crc16(data: bytes, crc: int = 0xFFFF) -> int:
    """The WSG's CRC-16 of ``data`` (module docstring), continuing from ``crc``."""
    for byte in data:
        crc = CRC_TABLE[(crc ^ byte) & 0xFF] ^ (crc >> 8)
    return crc


def encode(command: int, payload: bytes = b"") -> bytes:
    """One message: preamble, id, length, payload, CRC."""
    head = PREAMBLE + struct.pack("<BH", command, len(payload)) + payload
    return head + struct.pack("<H", crc16(head))


class GripperError(RegraspError):
    """The gripper refused a command, answered garbage, or could not be reached."""


def status_name(code: int) -> str:
    return STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else f"status {code}"


class Transport(Protocol):
    """Bytes to and from the gripper: a TCP socket, or a dry run's printout. ``receive``
    returns exactly ``n`` bytes, or raises GripperError once ``time.monotonic()`` passes
    ``deadline`` (None: no deadline)."""

    def send(self, data: bytes) -> None: ...
    def receive(self, n: int, deadline: float | None = None) -> bytes: ...
    def close(self) -> None: ...


class TcpTransport:
    def __init__(self, host: str, port: int = DEFAULT_PORT, timeout_s: float = 10.0):
        if not (isinstance(timeout_s, int | float) and math.isfinite(timeout_s) and timeout_s > 0):
            raise GripperError(
                f"WSG-50: timeout must be a positive number of seconds, got {timeout_s!r}"
            )
        try:
            self.sock = socket.create_connection((host, port), timeout=timeout_s)
        except (OSError, UnicodeError, ValueError, OverflowError) as exc:
            raise GripperError(f"WSG-50 at {host}:{port}: cannot connect ({exc})") from exc
        self.where, self.timeout_s = f"{host}:{port}", float(timeout_s)

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except OSError as exc:  # reset, broken pipe: the gripper went away
            raise GripperError(f"WSG-50 at {self.where}: cannot send ({exc})") from exc

    def receive(self, n: int, deadline: float | None = None) -> bytes:
        out = b""
        while len(out) < n:
            left = self.timeout_s if deadline is None else deadline - time.monotonic()
            if left <= 0:
                raise GripperError(f"WSG-50 at {self.where}: no complete answer in time")
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(n - len(out))
            except TimeoutError as exc:
                raise GripperError(f"WSG-50 at {self.where}: no answer in time") from exc
            except OSError as exc:
                raise GripperError(f"WSG-50 at {self.where}: connection lost ({exc})") from exc
            if not chunk:
                raise GripperError(f"WSG-50 at {self.where}: connection closed")
            out += chunk
        return out

    def close(self) -> None:
        self.sock.close()


def read_message(transport: Transport, deadline: float | None = None) -> tuple[int, bytes]:
    """(command id, payload) of the next message, its CRC checked; bytes before a preamble
    are skipped, as the vendor's receiver does, until ``deadline`` (``time.monotonic()``)."""
    seen = 0
    while seen < len(PREAMBLE):
        seen = seen + 1 if transport.receive(1, deadline) == PREAMBLE[:1] else 0
    head = transport.receive(3, deadline)
    command, length = struct.unpack("<BH", head)
    rest = transport.receive(length + 2, deadline)
    if crc16(PREAMBLE + head + rest) != 0:
        raise GripperError(f"WSG-50: checksum error in the answer to command 0x{command:02x}")
    return command, rest[:length]


@dataclass
class WSG50:
    """The gripper's commands (module docstring), over ``transport``."""

    transport: Transport
    speed_mm_s: float = 50.0
    # One deadline per command, for the whole exchange (resynchronising, pending answers,
    # slow bytes); the transport's own timeout when it has one.
    timeout_s: float | None = None

    @classmethod
    def connect(
        cls, host: str, port: int = DEFAULT_PORT, timeout_s: float = 10.0, speed_mm_s: float = 50.0
    ) -> WSG50:
        transport = TcpTransport(host, port, timeout_s)
        return cls(transport, _checked(speed_mm_s, SPEED_MM_S, "speed"), transport.timeout_s)

    def command(self, command: int, payload: bytes = b"", pending: bool = False) -> bytes:
        """Send one command and return its answer's payload after the status; a pending
        command's result is waited for. GripperError names a refusal."""
        self.transport.send(encode(command, payload))
        deadline = None if self.timeout_s is None else time.monotonic() + self.timeout_s
        while True:
            answered, data = read_message(self.transport, deadline)
            name = COMMAND_NAMES.get(command, f"0x{command:02x}")
            if answered != command:
                raise GripperError(f"WSG-50: answer to 0x{answered:02x}, expected {name}")
            if len(data) < 2:
                raise GripperError(f"WSG-50: {name} answered without a status code")
            status = struct.unpack("<H", data[:2])[0]
            if status == E_CMD_PENDING and pending:
                continue
            if status != E_SUCCESS:
                raise GripperError(f"WSG-50: {name} failed: {status_name(status)}")
            return data[2:]

    def _float(self, command: int) -> float:
        data = self.command(command, NO_AUTO_UPDATE)
        if len(data) != 4:
            raise GripperError(f"WSG-50: {COMMAND_NAMES[command]} answered {len(data)} bytes")
        value = struct.unpack("<f", data)[0]
        if not math.isfinite(value):
            raise GripperError(f"WSG-50: {COMMAND_NAMES[command]} answered {value}")
        return value

    def home(self) -> None:
        """Reference the fingers (the default direction); needed once after power-up."""
        self.command(HOMING, b"\x00", pending=True)

    def move(self, width_mm: float, speed_mm_s: float | None = None) -> None:
        """Preposition the fingers to ``width_mm`` (absolute; stop when blocked)."""
        w = _checked(width_mm, STROKE_MM, "width")
        v = _checked(speed_mm_s or self.speed_mm_s, SPEED_MM_S, "speed")
        self.command(MOVE, struct.pack("<Bff", 0x02, w, v), pending=True)

    def set_force_limit(self, force_n: float) -> None:
        self.command(SET_FORCE_LIMIT, struct.pack("<f", _checked(force_n, FORCE_N, "force")))

    def grasp(
        self, force_n: float, part_width_mm: float = 0.0, speed_mm_s: float | None = None
    ) -> str:
        """Close on a part with ``force_n``: set the force limit, then grasp a part of
        nominal width ``part_width_mm`` (the gripper's clamping travel, set in its web
        interface, must cover the objects' widths). Returns the grasping state; a grasp that
        finds no part is no error."""
        self.set_force_limit(force_n)
        w = _checked(part_width_mm, STROKE_MM, "part width")
        v = _checked(speed_mm_s or self.speed_mm_s, SPEED_MM_S, "speed")
        try:
            self.command(GRASP, struct.pack("<ff", w, v), pending=True)
        except GripperError as exc:
            if "E_CMD_FAILED" not in str(exc) or self.grasping_state() != "no part found":
                raise
        return self.grasping_state()

    def release(self, width_mm: float = STROKE_MM[1], speed_mm_s: float | None = None) -> None:
        """Open to ``width_mm``, letting go of the part."""
        w = _checked(width_mm, STROKE_MM, "width")
        v = _checked(speed_mm_s or self.speed_mm_s, SPEED_MM_S, "speed")
        self.command(RELEASE, struct.pack("<ff", w, v), pending=True)

    def width_mm(self) -> float:
        return self._float(GET_WIDTH)

    def force_n(self) -> float:
        return self._float(GET_FORCE)

    def grasping_state(self) -> str:
        data = self.command(GRASPING_STATE, NO_AUTO_UPDATE)
        if len(data) != 1 or data[0] >= len(GRASPING_STATES):
            raise GripperError(f"WSG-50: grasping state answered {data.hex()}")
        return GRASPING_STATES[data[0]]

    def stop(self) -> None:
        self.command(STOP)

    def ack_fault(self) -> None:
        """Acknowledge a fault (the payload is the text "ack")."""
        self.command(ACK_FAULT, b"ack")

    def close(self) -> None:
        """Announce the disconnect, then close the connection (a gripper already gone is
        not an error here: the error that lost it was reported)."""
        try:
            self.command(DISCONNECT)
        except GripperError:
            pass
        finally:
            self.transport.close()


def _checked(value: float, bounds: tuple[float, float], what: str) -> float:
    value = float(value)
    if not bounds[0] <= value <= bounds[1]:
        units = {"width": "mm", "part width": "mm", "speed": "mm/s", "force": "N"}[what]
        raise GripperError(
            f"WSG-50: {what} {value:g} {units} outside [{bounds[0]:g}, {bounds[1]:g}] {units}"
        )
    return value


class DryRunTransport:
    """No gripper: each message is printed (command, arguments, bytes) and answered as a
    WSG-50 would answer it, so a dry run exercises the driver's own encoding."""

    def __init__(self, log=print):
        self.log, self._answers = log, bytearray()
        self.width_mm, self.force_limit_n, self.state = STROKE_MM[1], FORCE_N[0], 0

    def send(self, data: bytes) -> None:
        command, payload = data[3], data[6:-2]
        name = COMMAND_NAMES.get(command, f"0x{command:02x}")
        self.log(f"wsg50 {name}{_arguments(command, payload)}  [{data.hex(' ')}]")
        value = b""
        if command in (MOVE, RELEASE):
            self.width_mm = struct.unpack("<f", payload[1:5] if command == MOVE else payload[:4])[0]
            self.state = 0
        elif command == GRASP:
            self.width_mm, self.state = struct.unpack("<f", payload[:4])[0], 4  # holding
        elif command == SET_FORCE_LIMIT:
            self.force_limit_n = struct.unpack("<f", payload)[0]
        elif command == GET_WIDTH:
            value = struct.pack("<f", self.width_mm)
        elif command == GET_FORCE:
            value = struct.pack("<f", self.force_limit_n if self.state == 4 else 0.0)
        elif command == GRASPING_STATE:
            value = bytes([self.state])
        self._answers += encode(command, struct.pack("<H", E_SUCCESS) + value)

    def receive(self, n: int, deadline: float | None = None) -> bytes:
        out, self._answers = bytes(self._answers[:n]), self._answers[n:]
        return out

    def close(self) -> None:
        pass


def _arguments(command: int, payload: bytes) -> str:
    if command == MOVE:
        return " width {:.1f} mm speed {:.0f} mm/s".format(*struct.unpack("<ff", payload[1:]))
    if command in (GRASP, RELEASE):
        return " width {:.1f} mm speed {:.0f} mm/s".format(*struct.unpack("<ff", payload))
    if command == SET_FORCE_LIMIT:
        return " {:.1f} N".format(*struct.unpack("<f", payload))
    return ""
