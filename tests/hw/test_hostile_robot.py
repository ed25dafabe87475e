"""`run-hw` and the WSG-50 client against hostile or careless input: the whole config checked
before any command is sent, adapters only by registered name and never built in a dry run,
YAML aliases bounded, and one deadline per gripper command."""

from __future__ import annotations

import math
import socket
import struct
import threading
import time

import pytest
import yaml
from fake_wsg50 import FakeWSG50
from test_run_hw import _hardware_yaml

from regrasp.cli.main import main
from regrasp.hw import wsg50 as W


def _edit(config: str, **changes) -> None:
    data = yaml.safe_load(open(config))
    for dotted, value in changes.items():
        node, *path, last = [data, *dotted.split("__")]
        for key in path:
            node = node.setdefault(key, {})
        node[last] = value
    with open(config, "w") as fh:
        yaml.safe_dump(data, fh)


BAD = [
    ({"gripper__speed_mm_s": -50}, "gripper.speed_mm_s must be within [5, 420]"),
    ({"gripper__speed_mm_s": 1e9}, "gripper.speed_mm_s must be within [5, 420]"),
    ({"gripper__open_width_mm": 500.0}, "gripper.open_width_mm must be within [0, 110]"),
    ({"gripper__timeout_s": -1.0}, "gripper.timeout_s must be within (0, 600]"),
    ({"gripper__host": "bad host; rm -rf /"}, "gripper.host must be a host name"),
    ({"gripper__port": 70000}, "gripper.port must be within [1, 65535]"),
    ({"gelsight_left__crop_px": [-5, 0, 0, 0]}, "gelsight_left.crop_px must be 4 pixel counts"),
    ({"camera__intrinsics": [float("nan"), 500.0, 64.0, 48.0]}, "camera.intrinsics fx"),
    ({"camera__depth_scale_m": -0.001}, "camera.depth_scale_m must be within (0, 1]"),
    ({"camera__camera_to_table": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
     "camera.camera_to_table must be a rigid transform"),
    ({"threshold": 5.0}, "threshold must be within (0, 1]"),
    ({"threshold": -1.0}, "threshold must be within (0, 1]"),
    ({"arm__start_pose": [0.0, 0.0, float("inf"), 0.0]}, "arm.start_pose[2] must be a finite"),
    ({"workspace": {"x_range_m": [0.3, -0.3]}}, "workspace.x_range_m must have low < high"),
    ({"object_name": "box\n"}, "object_name must use only letters"),
]  # fmt: skip


@pytest.mark.parametrize("changes, says", BAD, ids=[s.split()[0] for _, s in BAD])
def test_the_whole_config_is_checked_before_any_command(
    tmp_path, tiny_model, capsys, changes, says
):
    config = _hardware_yaml(tmp_path, tiny_model)
    _edit(config, **changes)
    out = tmp_path / "run"
    assert main(["run-hw", config, "--out", str(out), "--dry-run"]) == 2
    captured = capsys.readouterr()
    assert says in captured.err and captured.err.count("\n") == 1, captured.err
    assert "wsg50" not in captured.out and "arm move_to" not in captured.out  # nothing sent
    assert not out.exists()


def test_an_adapter_is_a_registered_name_never_any_importable_callable(
    tmp_path, tiny_model, capsys
):
    """`subprocess:Popen` would run a command: refused by name, in a dry run as in a real run,
    and never called."""
    marker = tmp_path / "ran"
    config = _hardware_yaml(tmp_path, tiny_model)
    _edit(config, arm__adapter="subprocess:Popen",
          arm__options={"args": ["touch", str(marker)]})  # fmt: skip
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert "'subprocess:Popen' is not a registered adapter" in capsys.readouterr().err
    time.sleep(0.2)
    assert not marker.exists()


def test_a_registered_adapter_is_built_only_for_a_real_run(
    tmp_path, tiny_model, monkeypatch, capsys
):
    """An entry point in the group regrasp.adapters names a frame source; a dry run never
    builds it (it needs recorded frames), a real run would."""
    dist = tmp_path / "site" / "fake_adapters-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-adapters\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[regrasp.adapters]\nbuilt = fake_source_mod:Source\n")
    (tmp_path / "site" / "fake_source_mod.py").write_text(
        "BUILT = []\nclass Source:\n    def __init__(self, **kw):\n        BUILT.append(kw)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    from regrasp.hw.adapters import load_adapter, registered_adapters

    assert "built" in registered_adapters()
    config = _hardware_yaml(tmp_path, tiny_model)
    _edit(config, gelsight_left__source={"adapter": "built", "options": {"gain": 2}})
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert "is not built in a dry run" in capsys.readouterr().err
    import fake_source_mod

    assert fake_source_mod.BUILT == []
    load_adapter("built", {"gain": 2}, "x")  # what a real run does
    assert fake_source_mod.BUILT == [{"gain": 2}]


def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path, tiny_model, capsys):
    """Nine levels of nine aliases under an adapter's free-form options: a few hundred bytes
    that expand to 387 million values (the config's JSON copy took minutes and gigabytes)."""
    config = _hardware_yaml(tmp_path, tiny_model)
    data = yaml.safe_load(open(config))
    level = ["lol"] * 9
    for _ in range(8):
        level = [level] * 9  # shared: safe_dump writes anchors and aliases
    data["arm"]["options"] = {"payload": level}
    text = yaml.safe_dump(data)
    assert len(text) < 4000 and "*id" in text
    (tmp_path / "robot.yaml").write_text(text)
    t0 = time.perf_counter()
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert time.perf_counter() - t0 < 10
    assert "aliases expand to more than 100,000 values" in capsys.readouterr().err


class _Hostile:
    """A server that answers every request with ``behaviour``: endless bytes that are no
    preamble, endless pending replies, or one byte every 1.5 s."""

    def __init__(self, behaviour: str):
        self.behaviour, self.stop = behaviour, threading.Event()
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        conn, _ = self.server.accept()
        with conn:
            request = conn.recv(4096)
            command = request[3]
            pending = W.encode(command, struct.pack("<H", W.E_CMD_PENDING))
            ok = W.encode(command, struct.pack("<H", W.E_SUCCESS) + struct.pack("<f", 1.0))
            try:
                while not self.stop.is_set():
                    if self.behaviour == "noise":
                        conn.sendall(b"\x00\x13" * 512)
                        time.sleep(0.01)
                    elif self.behaviour == "pending":
                        conn.sendall(pending)
                        time.sleep(0.05)
                    else:
                        for byte in ok:
                            conn.sendall(bytes([byte]))
                            time.sleep(1.5)
            except OSError:
                return

    def close(self) -> None:
        self.stop.set()
        self.server.close()


@pytest.mark.parametrize("behaviour", ["noise", "pending", "slow"])
def test_one_deadline_covers_a_whole_command(behaviour):
    """timeout_s 2: the command fails in about 2 s, not when the server gives up (it never
    does here; before the deadline these blocked for as long as the server talked)."""
    server = _Hostile(behaviour)
    try:
        g = W.WSG50.connect("127.0.0.1", server.port, timeout_s=2.0)
        t0 = time.perf_counter()
        with pytest.raises(W.GripperError, match="in time"):
            if behaviour == "pending":
                g.home()  # a command that waits on pending replies
            else:
                g.width_mm()
        assert time.perf_counter() - t0 < 3.5
        g.transport.close()
    finally:
        server.close()


def test_a_non_finite_reply_is_refused():
    fake = FakeWSG50()
    try:
        g = W.WSG50.connect("127.0.0.1", fake.port, timeout_s=2.0)
        fake.width_mm = math.nan
        with pytest.raises(W.GripperError, match="answered nan"):
            g.width_mm()
    finally:
        fake.close()
