"""write the scene's MJCF (scene.xml, its textures, a home keyframe) for MuJoCo's own viewer

The scene is the one ``sim snapshot`` renders for the same flags; the ``home`` keyframe holds the arm at the
observation pose with the gripper open. Nothing is simulated: the model is only written.
"""

from __future__ import annotations

import argparse

from armsight.cli.sim_common import add_scenario_arguments, scenario_from_args
from armsight.validate import OUT_DIR


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)  # with --profile
    parser.add_argument("--out", type=OUT_DIR, required=True,
                        help="folder for scene.xml and the texture files it names")


def main(args: argparse.Namespace) -> int:
    from armsight.sim.model.export import export_model, write_model

    scenario = scenario_from_args(args)
    written = write_model(export_model(scenario, args.profile), args.out)
    scene, assets = written[0], written[1:]
    print(f"wrote {scene} and {len(assets)} texture files ({', '.join(p.name for p in assets)}); "
          f"open it with: python -m mujoco.viewer --mjcf {scene} (keyframe 'home': the observation pose)")
    return 0
