"""The WSG-50 driver against a local server speaking the gripper's byte protocol."""

from __future__ import annotations

import socket
import struct

import pytest
from fake_wsg50 import FakeWSG50

from regrasp.hw import wsg50 as W

# Weiss Robotics' table (checksum.c of the wsg_50 ROS driver): its first row and last row.
VENDOR_TABLE_HEAD = (0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7)
VENDOR_TABLE_TAIL = (0x6E17, 0x7E36, 0x4E55, 0x5E74, 0x2E93, 0x3EB2, 0x0ED1, 0x1EF0)


def test_checksum_is_the_vendors():
    assert W.CRC_TABLE[:8] == VENDOR_TABLE_HEAD and W.CRC_TABLE[-8:] == VENDOR_TABLE_TAIL
    assert W.crc16(W.PREAMBLE) == W.PREAMBLE_CRC == 0x50F5  # msg.c's constant
    msg = W.encode(W.HOMING, b"\x00")
    assert msg[:7] == bytes.fromhex("aaaaaa20010000")
    assert W.crc16(msg) == 0  # over a whole message, CRC included
    assert W.crc16(msg[:-1] + bytes([msg[-1] ^ 1])) != 0


@pytest.fixture
def gripper():
    fake = FakeWSG50()
    g = W.WSG50.connect("127.0.0.1", fake.port, timeout_s=2.0)
    yield g, fake
    g.transport.close()
    fake.close()


def test_a_grasp_session(gripper):
    g, fake = gripper
    g.home()
    g.move(80.0, 100.0)
    assert g.width_mm() == pytest.approx(80.0)
    assert g.grasp(12.5) == W.HOLDING
    assert g.width_mm() == pytest.approx(40.0) and g.force_n() == pytest.approx(12.5)
    g.release(100.0)
    assert g.grasping_state() == "idle" and g.width_mm() == pytest.approx(100.0)
    sent = dict(fake.requests)
    assert struct.unpack("<Bff", sent[W.MOVE]) == (0x02, 80.0, 100.0)  # absolute, stop on block
    assert struct.unpack("<f", sent[W.SET_FORCE_LIMIT])[0] == pytest.approx(12.5)
    assert struct.unpack("<ff", sent[W.GRASP]) == (0.0, 50.0)
    assert sent[W.HOMING] == b"\x00" and sent[W.GET_WIDTH] == b"\x00\x00\x00"
    order = [c for c, _ in fake.requests]
    assert order.index(W.SET_FORCE_LIMIT) < order.index(W.GRASP)
    g.close()
    assert fake.requests[-1][0] == W.DISCONNECT


def test_no_part_is_no_error(gripper):
    g, fake = gripper
    fake.part_width_mm = None
    assert g.grasp(10.0) == "no part found"


def test_values_outside_the_limits_are_refused_before_sending(gripper):
    g, fake = gripper
    for call, match in (
        (lambda: g.grasp(90.0), "force 90 N outside \\[5, 80\\] N"),
        (lambda: g.move(120.0), "width 120 mm"),
        (lambda: g.release(50.0, 1.0), "speed 1 mm/s"),
    ):
        with pytest.raises(W.GripperError, match=match):
            call()
    assert fake.requests == []


def test_faults_are_named(gripper):
    g, fake = gripper
    fake.refuse[W.MOVE] = W.STATUS_NAMES.index("E_AXIS_BLOCKED")
    with pytest.raises(W.GripperError, match="move failed: E_AXIS_BLOCKED"):
        g.move(30.0)
    fake.corrupt_next = True
    with pytest.raises(W.GripperError, match="checksum error"):
        g.width_mm()


def test_bytes_before_a_preamble_are_skipped(gripper):
    g, fake = gripper
    fake.noise_before_answer = b"\x00\xaa\x13\xaa\xaa\x37"  # AA bytes, but no preamble
    assert g.grasping_state() == "idle"


def test_unreachable_or_silent_grippers():
    free = socket.create_server(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    with pytest.raises(W.GripperError, match=f"127.0.0.1:{port}: cannot connect"):
        W.WSG50.connect("127.0.0.1", port, timeout_s=1.0)
    fake = FakeWSG50()
    fake.silent = True
    g = W.WSG50.connect("127.0.0.1", fake.port, timeout_s=0.3)
    with pytest.raises(W.GripperError, match="no answer in time"):
        g.width_mm()
    g.transport.close()
    fake.close()
    gone = FakeWSG50()
    g = W.WSG50.connect("127.0.0.1", gone.port, timeout_s=1.0)
    g.home()
    real = g.transport.sock

    class Reset:  # what the socket does when the gripper resets the connection
        def sendall(self, data):
            raise BrokenPipeError(32, "Broken pipe")

        def recv(self, n):
            raise ConnectionResetError(104, "Connection reset by peer")

        def settimeout(self, seconds):
            pass

    g.transport.sock = Reset()
    with pytest.raises(W.GripperError, match="cannot send"):
        g.width_mm()
    with pytest.raises(W.GripperError, match="connection lost"):
        W.read_message(g.transport)
    real.close()
    gone.close()


def test_the_dry_run_prints_what_it_would_send():
    lines = []
    g = W.WSG50(W.DryRunTransport(lines.append))
    assert g.grasp(8.0) == W.HOLDING
    assert g.force_n() == pytest.approx(8.0)
    assert lines[0].startswith("wsg50 set_force_limit 8.0 N  [aa aa aa 32 04 00")
    assert lines[1].startswith("wsg50 grasp width 0.0 mm speed 50 mm/s  [aa aa aa 25 08 00")
