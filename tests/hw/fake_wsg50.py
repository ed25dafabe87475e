"""A WSG-50 on localhost: a TCP server speaking the gripper's byte protocol, with a finger
model just rich enough for the driver's tests (a part of some width between the fingers, or
none), and faults to inject: a corrupt checksum, a refused command, bytes before a preamble,
silence."""

from __future__ import annotations

import socket
import struct
import threading

from regrasp.hw import wsg50 as W

E_CMD_FAILED = W.STATUS_NAMES.index("E_CMD_FAILED")


class FakeWSG50:
    def __init__(self, part_width_mm: float | None = 40.0):
        self.part_width_mm = part_width_mm
        self.width_mm, self.force_limit_n, self.state = 110.0, 40.0, 0
        self.requests: list[tuple[int, bytes]] = []
        self.corrupt_next = False
        self.refuse: dict[int, int] = {}  # command id -> status code to answer with
        self.noise_before_answer = b""
        self.silent = False
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.close()

    def _serve(self) -> None:
        try:
            conn, _ = self.server.accept()
        except OSError:
            return
        with conn:
            buf = b""
            while True:
                try:
                    data = conn.recv(4096)
                except OSError:
                    return
                if not data:
                    return
                buf += data
                while (start := buf.find(W.PREAMBLE)) >= 0 and len(buf) >= start + 8:
                    command, length = struct.unpack("<BH", buf[start + 3 : start + 6])
                    end = start + 6 + length + 2
                    if len(buf) < end:
                        break
                    msg, buf = buf[start:end], buf[end:]
                    assert W.crc16(msg) == 0, "the driver sent a bad checksum"
                    self.requests.append((command, msg[6:-2]))
                    if not self.silent:
                        conn.sendall(self._answer(command, msg[6:-2]))

    def _message(self, command: int, status: int, value: bytes = b"") -> bytes:
        msg = W.encode(command, struct.pack("<H", status) + value)
        if self.corrupt_next:
            self.corrupt_next = False
            msg = msg[:-1] + bytes([msg[-1] ^ 0xFF])
        return self.noise_before_answer + msg

    def _answer(self, command: int, payload: bytes) -> bytes:
        if command in self.refuse:
            return self._message(command, self.refuse[command])
        if command in (W.HOMING, W.MOVE, W.GRASP, W.RELEASE):
            return self._message(command, W.E_CMD_PENDING) + self._result(command, payload)
        return self._result(command, payload)

    def _result(self, command: int, payload: bytes) -> bytes:
        if command == W.HOMING:
            self.width_mm = 110.0
            return self._message(command, W.E_SUCCESS)
        if command == W.MOVE:
            self.width_mm = struct.unpack("<f", payload[1:5])[0]
            return self._message(command, W.E_SUCCESS)
        if command == W.GRASP:
            if self.part_width_mm is None:
                self.width_mm, self.state = 0.0, 2  # no part found
                return self._message(command, E_CMD_FAILED)
            self.width_mm, self.state = self.part_width_mm, 4  # holding
            return self._message(command, W.E_SUCCESS)
        if command == W.RELEASE:
            self.width_mm, self.state = struct.unpack("<f", payload[:4])[0], 0
            return self._message(command, W.E_SUCCESS)
        if command == W.SET_FORCE_LIMIT:
            self.force_limit_n = struct.unpack("<f", payload)[0]
            return self._message(command, W.E_SUCCESS)
        values = {
            W.GET_WIDTH: struct.pack("<f", self.width_mm),
            W.GET_FORCE: struct.pack("<f", self.force_limit_n if self.state == 4 else 0),
            W.GRASPING_STATE: bytes([self.state]),
        }
        if command in values:
            return self._message(command, W.E_SUCCESS, values[command])
        if command in (W.STOP, W.ACK_FAULT, W.DISCONNECT):
            return self._message(command, W.E_SUCCESS)
        return self._message(command, W.STATUS_NAMES.index("E_CMD_UNKNOWN"))
