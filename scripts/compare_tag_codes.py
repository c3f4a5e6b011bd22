"""The tags the sorting detector finds (decoding against the wanted codes only) against the whole tag36h11 family
then the id filter, bit for bit, on many bench frames.

    .venv/bin/python scripts/compare_tag_codes.py [--frames 400] [--realism nominal realistic harsh]

Renders the bench's scenes (``armsight.bench.vision.render_frames``; about 0.6 s a frame), gives the detector
each frame's camera as ``bench vision`` does, and compares ids, corners and their order on the region's L
channel; prints one line per realism level and exits 1 if any frame differs.
"""

from __future__ import annotations

import argparse
import sys

import cv2
import numpy as np

from armsight.bench.vision import _camera_for, render_frames
from armsight.robot.profile_registry import DEFAULT_PROFILE, get_profile
from armsight.vision.color_detect import FrameBuffers
from armsight.vision.sorting_detector import SortingDetector


def whole_family(det, gray: np.ndarray) -> tuple[list[int], np.ndarray]:
    whole = cv2.aruco.ArucoDetector(det.dictionary, det.params)
    corners, found, _ = whole.detectMarkers(gray)
    found = [] if found is None else found.ravel().tolist()
    keep = sorted((k for k, i in enumerate(found) if i in det.ids), key=found.__getitem__)
    return [found[k] for k in keep], np.array([corners[k] for k in keep], dtype=np.float64).reshape(-1, 4, 2)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=400)
    p.add_argument("--realism", nargs="+", default=["nominal", "realistic", "harsh"])
    args = p.parse_args()
    cv2.setNumThreads(1)
    profile = get_profile(DEFAULT_PROFILE)
    differ = 0
    for realism in args.realism:
        det = SortingDetector()
        tags = other = bad = 0
        for f in render_frames(args.frames, profile, realism=realism):
            det.set_camera(_camera_for(f, "fk", profile))
            crop = det.roi.crop(f.image)
            gray = cv2.extractChannel(FrameBuffers.make(*crop.shape[:2]).blur_to_lab(crop), 0)
            ids, corners = det.tags.detect_corners(gray)
            want_ids, want_corners = whole_family(det.tags, gray)
            _, every, _ = cv2.aruco.ArucoDetector(det.tags.dictionary, det.tags.params).detectMarkers(gray)
            other += 0 if every is None else sum(i not in det.tags.ids for i in every.ravel().tolist())
            tags += len(want_ids)
            if ids.tolist() != want_ids or not np.array_equal(corners, want_corners):
                bad += 1
        print(f"{realism}: frames {args.frames}, wanted tags {tags}, tags of other ids {other}, "
              f"frames that differ {bad}")
        differ += bad
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
