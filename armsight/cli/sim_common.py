"""Flags shared by the ``armsight sim`` commands: they mirror :class:`armsight.sim.scenario.ScenarioConfig`."""

from __future__ import annotations

import argparse

from armsight.bringup.world import add_profile_argument
from armsight.errors import ConfigError
from armsight.validate import non_negative


def add_scenario_arguments(parser: argparse.ArgumentParser, blocks_default: int = 6) -> None:
    g = parser.add_argument_group("scenario")
    g.add_argument("--seed", type=int, default=0, help="scene seed (same seed, same scene)")
    add_profile_argument(parser)
    g.add_argument("--blocks", type=non_negative(int), default=blocks_default, help="number of blocks")
    g.add_argument("--labels", default=None,
                   help="comma-separated block labels (red,green,blue,tag1,tag2,tag3); overrides --blocks")
    g.add_argument("--touching-pairs", type=non_negative(int), default=0,
                   help="pairs of same-label blocks face to face")
    g.add_argument("--calibration-tag", action="store_true", help="lay the calibration tag (id 100) down")
    g.add_argument("--light-variation", action="store_true", help="random light intensity and position")
    g.add_argument("--shade-variation", action="store_true", help="random block shades (inside thresholds)")
    g.add_argument("--sensor-noise", action="store_true", help="Gaussian sensor noise on the wrist camera")
    g.add_argument("--lens-distortion", action="store_true", help="the USB camera's lens distortion")
    from armsight.sim.realism import add_realism_argument

    add_realism_argument(g)
    g.add_argument("--moving-target", default=None, help="red/green/blue/tag1..tag3/face on a carrier")


def scenario_from_args(args: argparse.Namespace):
    from armsight.sim.scenario import ScenarioConfig

    labels = None
    if args.labels:
        labels = [s.strip() for s in args.labels.split(",") if s.strip()]
    if args.blocks < 0:
        raise ConfigError("must be >= 0", key="--blocks", value=args.blocks)
    cfg = ScenarioConfig(seed=args.seed, blocks=args.blocks, labels=labels, touching_pairs=args.touching_pairs,
                         calibration_tag=args.calibration_tag, light_variation=args.light_variation,
                         shade_variation=args.shade_variation, sensor_noise=args.sensor_noise,
                         lens_distortion=args.lens_distortion, moving_target=args.moving_target,
                         realism=args.realism)
    cfg.validate()
    return cfg


def parse_pulses(text: str, count: int, key: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError("expected comma-separated integer pulses", key=key, value=text) from None
    if len(values) != count:
        raise ConfigError(f"expected {count} pulses", key=key, value=text)
    for v in values:
        if not 0 <= v <= 1000:
            raise ConfigError("pulses run 0..1000", key=key, value=text)
    return values
