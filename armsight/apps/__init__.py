"""The course's programs, one module each: ``armsight run NAME`` runs ``armsight/apps/NAME.py``.

How to add an app
-----------------
Create ``armsight/apps/<name>.py`` exposing ``SPEC = AppSpec(...)`` (:mod:`armsight.apps.base`); nothing
else needs registering: :func:`load_app` imports the module by name and :func:`app_names` lists every
module of this package that has a ``SPEC`` (helper modules simply have none). ``AppSpec`` fields:

- ``name``, ``summary`` (one line, the CLI's help);
- ``create(graph, ctx, settings) -> App``: build the app's node(s) on the graph. ``App`` (a
  :class:`armsight.graph.Node`) is in :mod:`armsight.apps.base`;
- ``settings_type``: the app's settings dataclass. Each field made with :func:`armsight.apps.flags.flag`
  is one flag (``--color``, ``--target``, ``--tag-id``, ``--roi`` ...: name, type, default and help from the
  field); the CLI parses them back into an instance, and the class's ``resolve(ctx)`` hook reads files and
  checks what needs more than one flag, raising :class:`armsight.errors.ConfigError` naming the flag (it
  prints in one line, before anything moves). Code builds the dataclass directly and calls
  :func:`armsight.apps.flags.resolve`;
- ``needs_arm``: False for the vision-only apps (they run with ``--camera file:PATH`` and no robot);
- ``default_duration``: simulated seconds when ``--duration`` is not given;
- ``scenario(args) -> dict``: ScenarioConfig fields of the app's default simulated scene;
- ``records_by_default``: without ``--out``/``--video`` the run still leaves ``runs/<UTC time>/summary.json``
  and ``video.mp4`` (colour sorting, the README's main command);
- ``moving_target``: a tracking app's :class:`~armsight.apps.base.MovingTarget` (the plane its target
  moves in, its start pose, the flag that takes the target's first box): ``armsight run`` then takes
  ``--path/--speed/--radius`` for it and, like ``armsight eval tracking``, moves the simulated target.

Helpers apps build on (they have no ``SPEC``): :mod:`~armsight.apps.base` (``App``, ``AppSpec``,
``AppContext``), :mod:`~armsight.apps.vision_app` (observation pose, then every frame to ``on_image``),
:mod:`~armsight.apps.table_app` and :mod:`~armsight.apps.table_view` (the work area seen from the
observation pose: pixel <-> table, ROI, one-pass detection), :mod:`~armsight.apps.pick_place` (the pick and
place recipe, solved through the kinematics service before moving) and :mod:`~armsight.apps.flags`.

What an app gets and does
-------------------------
Bringup (:mod:`armsight.bringup.launch`) builds the world, the graph and these nodes before the app:

- ``camera`` publishes ``/depth_cam/rgb/image_raw`` (:class:`~armsight.graph.messages.Image`, BGR) and
  ``/depth_cam/rgb/camera_info`` (:class:`~armsight.graph.messages.CameraInfo`) at 30 frames per second
  of the world's clock, while someone subscribes to the image;
- ``controller_manager`` takes :class:`~armsight.graph.messages.ServosPosition` (in pulses) on
  ``/servo_controller`` and publishes the servos' read-back on ``/controller_manager/servo_states`` and
  ``/controller_manager/joint_states``;
- ``kinematics`` answers ``/kinematics/set_pose_target`` (:class:`~armsight.graph.messages.SetPoseTarget`,
  ``armsight_msgs/srv/SetPoseTarget``: the vendor's request with the wrist's roll).

The app then gets ``start()``; it runs on timers, subscriptions and tasks (generators that ``yield``
seconds or conditions, :meth:`armsight.graph.Node.create_task`). It shows the course's windows with
``self.show(name, image)`` (each an Image topic; ``--out`` writes them as ``name.png``), calls
``self.report(text, **fields)`` for each line the course prints (JSON lines with ``--json``), returns its
result from ``summary()`` and ends the run early with ``finish(reason)``. Apps never import
:mod:`armsight.sim` or :mod:`armsight.devices`.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import TYPE_CHECKING

from armsight.errors import ConfigError

if TYPE_CHECKING:
    from armsight.apps.base import AppSpec

_NOT_APPS = {"base"}


def app_names() -> list[str]:
    names = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_") or info.name in _NOT_APPS:
            continue
        try:
            module = importlib.import_module(f"{__name__}.{info.name}")
        except ImportError:
            continue
        if hasattr(module, "SPEC"):
            names.append(info.name)
    return sorted(names)


def load_app(name: str) -> AppSpec:
    module_name = name.replace("-", "_")
    if not module_name.isidentifier() or module_name.startswith("_") or module_name in _NOT_APPS:
        raise ConfigError("unknown app", key="app", value=name)
    try:
        module = importlib.import_module(f"{__name__}.{module_name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{module_name}":
            raise
        raise ConfigError(f"unknown app; apps: {', '.join(app_names())}", key="app", value=name) from None
    spec = getattr(module, "SPEC", None)
    if spec is None:
        raise ConfigError("not an app", key="app", value=name)
    return spec
