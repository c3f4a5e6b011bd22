import numpy as np

from armsight.vision.roi import work_area_corners, work_area_roi

from .synth import project, sim_view


def test_work_area_roi_at_observation_pose_matches_the_facts():
    roi = work_area_roi(sim_view(), block_height=0.03, margin_px=0)
    # jetarm.md: raised work area lies roughly in columns 100-497, rows 150-449
    assert abs(roi.x - 100) <= 3 and abs(roi.x + roi.w - 498) <= 3
    assert abs(roi.y - 150) <= 3 and abs(roi.y + roi.h - 450) <= 3
    assert roi.polygon.shape == (4, 2)


def test_roi_contains_every_block_corner_and_clips_to_image():
    roi = work_area_roi(sim_view(), block_height=0.03)
    c = work_area_corners()
    px = project(np.vstack([c, c + (0, 0, 0.03)]))
    assert all(roi.contains(x, y) for x, y in px)
    tight = work_area_roi(sim_view(size=(300, 300)), block_height=0.03)
    assert tight.x + tight.w <= 300 and tight.y + tight.h <= 300
    img = np.zeros((480, 640, 3), np.uint8)
    assert roi.crop(img).shape == (roi.h, roi.w, 3)
