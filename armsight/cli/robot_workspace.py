"""Draw the reachable table region at the pick pitch, with the work area and the place positions."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2

from armsight.cli._kinematics_args import add_profile_argument, allow_negative_lists, numbers, profile_from
from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.robot.workspace import PICK_Z, draw_workspace, workspace_map
from armsight.validate import OUT_FILE, positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    allow_negative_lists(parser)
    parser.add_argument("--out", type=OUT_FILE, default="ws.png", help="PNG to write")
    parser.add_argument("--z", type=float, default=PICK_Z, help="tool-point height, metres (a cube's centre)")
    parser.add_argument("--pitch", type=float, default=None, help="requested pitch, degrees (default 80)")
    parser.add_argument("--pitch-range", default=None, metavar="MIN,MAX", help="absolute bounds (default -90,90)")
    parser.add_argument("--resolution", type=positive(), default=1.0, help="pitch step, degrees")
    parser.add_argument("--mm-per-px", type=positive(), default=1.0, help="map scale")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    add_profile_argument(parser)


def main(args: argparse.Namespace) -> int:
    profile = profile_from(args)
    pitch_range = None if args.pitch_range is None else tuple(numbers(args.pitch_range, 2, "--pitch-range"))
    if not args.mm_per_px > 0:
        raise ConfigError("the scale must be positive", key="--mm-per-px", value=args.mm_per_px)
    m = workspace_map(args.z, args.pitch, pitch_range, args.resolution, m_per_px=args.mm_per_px / 1000.0,
                      profile=profile)
    img, summary = draw_workspace(m, profile, default_catalogue())
    out = Path(args.out)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), img):
        raise ConfigError("could not write the image", file=str(out))
    summary = {"out": str(out), **summary}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"wrote {out} ({img.shape[1]}x{img.shape[0]})")
    print(f"tool point at z = {m.z:.3f} m, pitch {m.pitch:g} searched in [{m.pitch_range[0]:g}, "
          f"{m.pitch_range[1]:g}] at {m.resolution:g} deg")
    print(f"work area pickable: {100 * summary['work_area_pickable_fraction']:.1f} % "
          f"({100 * summary['work_area_at_pick_pitch_fraction']:.1f} % at the pick pitch)")
    for name, ok in summary["place_positions_pickable"].items():
        print(f"place {name:6s} {'pickable' if ok else 'NOT pickable'}")
    return 0
