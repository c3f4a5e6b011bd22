"""labelled frames -> lab_config.yaml: armsight calibrate colors [--realism LEVEL | --frames DIR]

Learns each colour's LAB thresholds from labelled frames and writes ``lab_config.yaml`` in the vendor's format
(the file's other colours and keys kept, from ``--lab-config``, default the shipped one). Under the simulator
the frames are labelled renders (the segmentation says which pixels are which colour's blocks) from
``--scenes`` seeded layouts at ``--realism``, two frames each (the moving shadow moves between them); on a real
arm give ``--frames DIR`` (saved PNGs) and the regions a person marked on them (``DIR/labels.yaml`` or
``--labels FILE``, see :func:`armsight.calibration.colors.load_marked_frames`). Reports, per colour, its margin
to the nearest other colour and to the table (LAB units) and the fractions of held-out pixels misclassified.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armsight.bringup.world import add_profile_argument
from armsight.calibration.colors import (
    SIM_SEED_BASE,
    learn_thresholds,
    load_marked_frames,
    score_config,
    simulated_frames,
)
from armsight.config.lab_config import load_lab_config, save_lab_config
from armsight.errors import ConfigError
from armsight.sim.realism import add_realism_argument

COLOURS = ("red", "green", "blue")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_profile_argument(parser)
    add_realism_argument(parser)
    parser.add_argument("--scenes", type=int, default=16, help="simulated layouts to render (default 16)")
    parser.add_argument("--seed-base", type=int, default=SIM_SEED_BASE, help="first simulated layout's seed")
    parser.add_argument("--frames", type=Path, default=None, help="folder of saved PNG frames (real arm)")
    parser.add_argument("--labels", type=Path, default=None, help="marked regions (YAML/JSON) for --frames")
    parser.add_argument("--colors", default=",".join(COLOURS), help="colours to learn (default red,green,blue)")
    parser.add_argument("--lab-config", default=None, help="lab_config.yaml whose other keys to keep")
    parser.add_argument("--out", type=Path, default=Path("lab_config.yaml"), help="lab_config.yaml to write")
    parser.add_argument("--json", action="store_true", help="print JSON")


def main(args: argparse.Namespace) -> int:
    colours = [c.strip() for c in args.colors.split(",") if c.strip()]
    if not colours:
        raise ConfigError("name at least one colour", key="--colors", value=args.colors)
    base = load_lab_config(args.lab_config)
    if args.frames is not None:
        frames = load_marked_frames(args.frames, args.labels)
        source = {"frames": str(args.frames)}
    else:
        if args.scenes < 1:
            raise ConfigError("must be >= 1", key="--scenes", value=args.scenes)
        frames = simulated_frames(args.profile, args.realism, scenes=args.scenes, seed_base=args.seed_base)
        source = {"realism": args.realism, "scenes": args.scenes, "seed_base": args.seed_base}
    cal = learn_thresholds(frames, colours, base)
    save_lab_config(cal.config, args.out)
    held = frames[3::4]
    result = {**source, **cal.as_dict(), "out": str(args.out),
              "vendor_defaults_heldout": score_config(held, load_lab_config(), colours) if held else None}
    if args.json:
        print(json.dumps(result, default=list))
    else:
        for c in cal.colours:
            print(f"{c.name}: min {list(c.lower)} max {list(c.upper)}; margin to {c.nearest_colour} "
                  f"{c.margin_to_nearest_colour}, to the table {c.margin_to_table} (LAB); held out: missed "
                  f"{c.heldout_missed}, taken {c.heldout_taken}")
        print(f"wrote {args.out}")
    return 0
