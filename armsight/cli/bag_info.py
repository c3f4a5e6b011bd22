"""summarise a rosbag2 bag: topics, types, message counts, duration, size

Reads ``metadata.yaml`` and the storage's index (nothing is deserialised): a bag written by
``armsight run APP --record DIR`` or by ``ros2 bag record``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armsight.bringup.bag import bag_info


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="DIR", type=Path, help="the bag's folder (with metadata.yaml)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def main(args: argparse.Namespace) -> int:
    info = bag_info(args.bag)
    if args.json:
        print(json.dumps(info.as_dict()))
        return 0
    print(f"bag: {info.path}")
    print(f"storage: {info.storage}")
    print(f"size: {info.size_bytes / 1e6:.1f} MB")
    print(f"duration: {info.duration_s:.3f} s ({info.start_s:.3f} .. {info.end_s:.3f})")
    print(f"messages: {info.messages}")
    width = max((len(t.name) for t in info.topics), default=0)
    tw = max((len(t.type) for t in info.topics), default=0)
    for t in info.topics:
        print(f"  {t.name:<{width}}  {t.type:<{tw}}  {t.count}")
    return 0
