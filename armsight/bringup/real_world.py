"""The real world: the controller board as servo bus, a real camera, wall time.

``--robot board:/dev/rrc`` drives the arm through :class:`~armsight.devices.board.BoardServoBus`;
``--robot none`` gives a bus that refuses to move (camera-only apps). The camera (``--camera usb:0`` or
``file:PATH``, with ``--camera-info FILE``) is required. The clock is the wall's
(:class:`~armsight.devices.clock.WallClock`): on the real arm, sleeping for real is what it should do.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from armsight.bringup.world import World, WorldOptions
from armsight.devices import board
from armsight.devices.clock import WallClock
from armsight.errors import ConfigError, DeviceError

# What a command that talks to the board itself needs besides the bus: the driver's error for a servo that
# does not answer, and the move durations the board accepts.
ServoNoAnswer = board.ServoNoAnswer
DURATION_MIN_S, DURATION_MAX_S = board.DURATION_MIN_S, board.DURATION_MAX_S


class NoRobotBus:
    """``--robot none``: there is no arm, and anything that tries to move or read it is told so."""

    MESSAGE = "no arm is connected (--robot none); give --robot board:/dev/rrc (or --sim) to move one"

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        raise DeviceError(self.MESSAGE)

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        raise DeviceError(self.MESSAGE)

    def stop(self) -> None:
        pass


def open_board(robot: str, **options: Any) -> board.BoardServoBus:
    """The controller board alone (``board:PORT`` or a bare port), for the commands that talk to it directly
    (``robot doctor``, ``robot move``, ``bench board``); ``options`` go to
    :class:`~armsight.devices.board.BoardServoBus`. The caller closes it (it is a context manager)."""
    return board.open_board(robot, **options)


def open_real_world(options: WorldOptions) -> World:
    from armsight.devices.cameras import open_camera

    if not options.camera:
        raise ConfigError("the real arm needs a camera: give --camera usb:0 (or file:PATH)", key="--camera")
    if options.robot != "none" and not options.robot.startswith("board:"):
        raise ConfigError("unknown robot; use 'board:/dev/rrc' or 'none'", key="--robot", value=options.robot)
    camera = open_camera(options.camera, options.camera_info)
    try:
        bus = (NoRobotBus() if options.robot == "none"
               else open_board(options.robot, servo_ids=options.profile.all_servo_ids))
    except BaseException:
        camera.close()
        raise
    world = World(bus=bus, camera=camera, clock=WallClock(), camera_info=camera.info,
                  profile=options.profile, is_sim=False)
    # Closed last to first: the servos stop before the camera is released.
    world.on_close.append(camera.close)
    if not isinstance(bus, NoRobotBus):
        world.on_close.append(bus.close)
    return world
