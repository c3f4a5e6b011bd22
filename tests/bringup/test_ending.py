"""How a run ends: unique run folders, atomic files, the reason in summary.json (issue 15 items 2 and 5)."""

import json
import threading
from datetime import UTC, datetime

import pytest

from armsight.apps import load_app
from armsight.bringup.ending import (
    MoveWatch,
    config_files_used,
    ended_by,
    plain_options,
    unique_run_dir,
    write_atomic,
    write_json_atomic,
)
from armsight.bringup.launch import RunOptions, default_run_dir, run_app
from armsight.errors import DeviceError, Interrupted, Terminated

from .fake_world import fake_world


def test_two_runs_started_in_the_same_second_get_two_folders(tmp_path):
    now = datetime(2026, 12, 14, 21, 0, 0, tzinfo=UTC)
    a, b = unique_run_dir(tmp_path, now), unique_run_dir(tmp_path, now)
    assert a != b and a.is_dir() and b.is_dir()
    assert a.name == "2026-12-14T21-00-00Z" and b.name == "2026-12-14T21-00-00Z-2"


def test_many_runs_at_once_never_share_a_folder(tmp_path):
    got = []
    threads = [threading.Thread(target=lambda: got.append(default_run_dir(tmp_path))) for _ in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(got)) == 12 and all(p.is_dir() for p in got)


def test_an_atomic_write_is_all_or_nothing(tmp_path):
    path = tmp_path / "summary.json"
    write_json_atomic(path, {"placed": 3})

    class Boom:
        def __str__(self):
            raise RuntimeError("cannot serialise")

    with pytest.raises(RuntimeError):
        write_json_atomic(path, {"placed": 4, "x": Boom()})
    assert json.loads(path.read_text()) == {"placed": 3}
    with pytest.raises(TypeError):
        write_atomic(path, 5)  # not bytes: nothing replaced, no temporary left
    assert json.loads(path.read_text()) == {"placed": 3}
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_the_reason_a_run_ended():
    assert ended_by(Terminated()) == "terminated"
    assert ended_by(Interrupted()) == "interrupted" and ended_by(KeyboardInterrupt()) == "interrupted"
    assert ended_by(DeviceError("controller board on /dev/x: read failed\nmore")) == \
        "error: controller board on /dev/x: read failed"


def test_options_and_config_files_are_recorded(tmp_path):
    (tmp_path / "lab_config.yaml").write_text("x: 1\n")
    opts = {"config_dir": tmp_path, "seed": 3, "out": tmp_path / "o", "_module": "x", "lab_config": None}
    assert plain_options(opts) == {"config_dir": str(tmp_path), "lab_config": None, "out": str(tmp_path / "o"),
                                   "seed": 3}
    assert config_files_used(opts) == [str(tmp_path / "lab_config.yaml")]


def test_a_move_watch_knows_a_move_still_under_way():
    world = fake_world()
    watch = MoveWatch(world.bus, world.clock)
    t0 = world.clock.now()
    watch.move(1.0, [(1, 600)])
    assert watch.in_flight(t0 + 0.5).targets == ((1, 600),)
    assert watch.in_flight(t0 + 1.5) is None


class FailingBus:
    """A bus whose port goes away after some moves."""

    def __init__(self, bus, moves):
        self.bus, self.moves, self.stops = bus, moves, 0

    def move(self, duration_s, targets):
        self.moves -= 1
        if self.moves < 0:
            raise DeviceError("controller board on /dev/x: write failed (the device is gone); unplugged?")
        self.bus.move(duration_s, targets)

    def read_positions(self, ids):
        return self.bus.read_positions(ids)

    def stop(self):
        self.stops += 1


def test_an_error_mid_run_still_stops_the_arm_and_writes_the_summary(tmp_path):
    world = fake_world()
    world.bus = FailingBus(world.bus, moves=0)
    with pytest.raises(DeviceError):
        run_app(load_app("camera_view"), None, world, RunOptions(duration=2.0, out=tmp_path, quiet=True, seed=4))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ended"] == "error: controller board on /dev/x: write failed (the device is gone); unplugged?"
    assert summary["seed"] == 4 and summary["arm_stopped"] is True
    assert world.bus.stops == 1 and isinstance(world.bus, FailingBus)  # the watch is gone again


def test_the_out_folder_exists_even_when_the_run_fails_at_once(tmp_path):
    world = fake_world()
    world.bus = FailingBus(world.bus, moves=0)
    out = tmp_path / "new" / "out"
    with pytest.raises(DeviceError):
        run_app(load_app("camera_view"), None, world, RunOptions(duration=2.0, out=out, quiet=True))
    assert (out / "summary.json").is_file()
