"""render a seeded scene: wrist.png, overview.png, scene.json

The arm stands at the observation pose with the gripper open; scene.json holds every block's label,
centre and yaw and the wrist camera's K and T_world_cam.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armsight.cli.sim_common import add_scenario_arguments, scenario_from_args
from armsight.validate import OUT_DIR


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument("--out", type=OUT_DIR, required=True, help="folder for wrist.png, overview.png, scene.json")
    parser.add_argument("--json", action="store_true", help="print the scene as JSON")


def main(args: argparse.Namespace) -> int:
    import cv2

    from armsight.bringup.sim_world import open_workcell
    from armsight.sim.scene_file import write_scene

    scenario = scenario_from_args(args)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    with open_workcell(scenario, args.profile) as cell:
        cv2.imwrite(str(out / "wrist.png"), cell.render_wrist())
        cv2.imwrite(str(out / "overview.png"), cell.render_overview())
        scene = write_scene(out / "scene.json", cell)
    if args.json:
        print(json.dumps(scene))
    else:
        print(f"wrote {out / 'wrist.png'}, {out / 'overview.png'}, {out / 'scene.json'} "
              f"({len(scene['blocks'])} blocks)")
    return 0
