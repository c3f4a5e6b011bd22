"""run a vision app on a recorded camera stream: armsight replay DIR --app NAME [app flags]

The bag's ``/depth_cam/rgb/image_raw`` and ``/depth_cam/rgb/camera_info`` (as ``armsight run APP --record``
writes them) feed the app frame by frame at their recorded stamps and rate, with no arm; the run ends with
the last frame. ``--record OUT`` records the replay in its turn, ``--out`` writes the app's windows. With
``--transport zenoh`` the replay's topics (the recorded camera, the app's results) are seen from other
processes at the recorded pace (``--fast``: as fast as the app goes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armsight.apps import flags, load_app
from armsight.bringup.bag import parse_topics
from armsight.bringup.launch import RunOptions
from armsight.bringup.transport_options import add_transport_arguments, transport_options
from armsight.bringup.world import add_profile_argument
from armsight.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="DIR", type=Path, help="the bag's folder (with metadata.yaml)")
    parser.add_argument("--app", metavar="NAME", help="the vision app (color_recognition, ...); its flags follow")
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)


def app_parser(spec) -> argparse.ArgumentParser:
    full = argparse.ArgumentParser(prog=f"armsight replay DIR --app {spec.name}", description=spec.summary)
    add_profile_argument(full)
    full.add_argument("--app", metavar="NAME", help=argparse.SUPPRESS)
    full.add_argument("--duration", type=float, default=None, help="seconds to run (default: the whole bag)")
    full.add_argument("--json", action="store_true", help="progress and the summary as JSON lines")
    full.add_argument("--out", type=Path, default=None, help="write the app's windows as PNGs here")
    full.add_argument("--record", type=Path, default=None, metavar="DIR", help="record the replay into a new bag")
    full.add_argument("--topics", default=None, metavar="A,B", help="with --record: only these topics")
    full.add_argument("--config-dir", type=Path, default=None,
                      help="folder with transform.yaml, lab_config.yaml, calibration.yaml")
    full.add_argument("--verbose", action="store_true", help="print INFO logs too")
    add_transport_arguments(full)
    full.add_argument("--fast", action="store_true",
                      help="with --transport zenoh: replay as fast as the app goes (default: at the recorded "
                           "pace, for whoever watches from other processes)")
    if spec.settings_type is not None:
        flags.add_flags(full.add_argument_group(spec.name), spec.settings_type)
    return full


def main(args: argparse.Namespace) -> int:
    from armsight.bringup.replay import replay

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--app", default=args.app)
    name = pre.parse_known_args(args.rest)[0].app
    if not name:
        raise ConfigError("say which app to replay", key="--app")
    spec = load_app(name)
    ns = app_parser(spec).parse_args(args.rest)
    if ns.duration is not None and ns.duration <= 0:
        raise ConfigError("must be positive", key="--duration", value=ns.duration)
    if ns.record is not None and ns.record.exists():
        raise ConfigError("the bag folder exists already; rosbag2 writes a new one", key="--record",
                          value=str(ns.record))
    transport = transport_options(ns)
    settings = flags.from_args(spec.settings_type, ns) if spec.settings_type is not None else None
    options = RunOptions(duration=ns.duration, json=ns.json, out=ns.out, verbose=ns.verbose,
                         config_dir=ns.config_dir, bag=ns.record, bag_topics=parse_topics(ns.topics),
                         real_time=transport.zenoh and not ns.fast)
    result = replay(spec, settings, args.bag, ns.profile, options, transport)
    if ns.json:
        print(json.dumps({"summary": result.summary}, default=str), flush=True)
    else:
        for key, value in result.summary.items():
            if not isinstance(value, list | dict):
                print(f"{key}: {value}")
        for path in result.files:
            print(f"wrote {path}")
    return 0
