import threading

import numpy as np

from armsight.vision import lab_lookup
from armsight.vision.sorting_detector import SortingDetector, SortingDetectorConfig

from .plain_path import assert_same_detections, plain_detections
from .synth import render, sim_view, top_center_px

_A = np.radians(20.0 - 90.0)
SCENE = [("red", 0.13, 0.055, 10.0), ("green", 0.205, -0.055, -30.0), ("blue", 0.21, 0.065, 40.0),
         ("tag1", 0.2, 0.005, 75.0), ("tag3", 0.12, -0.055, -160.0),
         # a touching pair, face to face
         ("blue", 0.15, -0.005, 20.0), ("blue", 0.15 + 0.0302 * np.cos(_A), -0.005 + 0.0302 * np.sin(_A), 20.0)]


def _match(dets, scene):
    errs = []
    for label, x, y, _ in scene:
        want = top_center_px(x, y)
        cands = [np.linalg.norm(np.array(d.center) - want) for d in dets if d.label == label]
        errs.append(min(cands) if cands else np.inf)
    return np.array(errs)


def test_one_pass_finds_colours_tags_and_touching_pair():
    det = SortingDetector(camera=sim_view())
    dets = det.detect(render(SCENE))
    assert len(dets) == len(SCENE)
    assert (_match(dets, SCENE) < 2.0).all()
    assert np.median(_match(dets, SCENE)) < 0.5
    assert sum(d.split for d in dets) == 2
    tags = [d for d in dets if d.is_tag]
    assert sorted(d.tag_id for d in tags) == [1, 3]
    for d in dets:
        assert -45.0 <= d.yaw_deg < 45.0 and d.corners.shape == (4, 2)
        assert abs(d.p_world[2] - 0.03) < 1e-9
    # world positions of the top-face centres come back too
    red = next(d for d in dets if d.label == "red")
    assert np.allclose(red.p_world[:2], (0.13, 0.055), atol=1e-3)
    assert abs(((red.world_yaw_deg - 10.0) + 45) % 90 - 45) < 1.0


def test_requested_labels_only_and_area_gate():
    cfg = SortingDetectorConfig(colors=("red",), tags=("tag3",))
    det = SortingDetector(camera=sim_view(), config=cfg)
    labels = sorted(d.label for d in det.detect(render(SCENE)))
    assert labels == ["red", "tag3"]
    tiny = SortingDetector(camera=sim_view(),
                           config=SortingDetectorConfig(area_range=(500.0, 1000.0), tags=()))
    assert tiny.detect(render(SCENE)) == []


def test_without_camera_model_reports_blob_rectangles():
    det = SortingDetector()
    dets = det.detect(render(SCENE[:3]))
    assert sorted(d.label for d in dets) == ["blue", "green", "red"]
    assert (_match(dets, SCENE[:3]) < 12.0).all()  # whole-blob centres: off by the visible side faces
    assert all(d.p_world is None for d in dets)



def test_one_pass_gives_what_the_plain_steps_give():
    """The per-frame path (buffers kept between frames, outlines fitted together, tags as arrays) against the
    plain functions, frame after frame on one detector: a touching pair, tags, blocks at other places."""
    rng = np.random.default_rng(3)
    scenes = [SCENE, SCENE[:3], [(lab, x + rng.uniform(-0.01, 0.01), y + rng.uniform(-0.01, 0.01), a + 13.0)
                                 for lab, x, y, a in SCENE]]
    det = SortingDetector(camera=sim_view())
    for scene in scenes + scenes[:1]:
        img = render(scene)
        dets = det.detect(img)
        assert len(dets) >= len(scene) - 1
        assert_same_detections(dets, plain_detections(det, img))


def test_looked_up_lab_gives_the_converted_detections_exactly():
    """With the LAB tables (the default with a camera model) and with cvtColor: every field the same, bit for bit,
    frame after frame, on clean and noisy frames."""
    rng = np.random.default_rng(4)
    looked_up = SortingDetector(camera=sim_view())
    converted = SortingDetector(camera=sim_view(), config=SortingDetectorConfig(lab_lookup=False))
    assert looked_up.wait_for_tables() and not converted.wait_for_tables()
    seen = 0
    for scene in (SCENE, SCENE[2:], SCENE):
        img = render(scene)
        for frame in (img, np.clip(img + rng.normal(0, 6, img.shape), 0, 255).astype(np.uint8)):
            a, b = looked_up.detect(frame), converted.detect(frame)
            seen += len(a)
            assert [(d.label, d.center, d.yaw_deg, d.area, d.world_yaw_deg, d.tag_id, d.split) for d in a] == \
                [(d.label, d.center, d.yaw_deg, d.area, d.world_yaw_deg, d.tag_id, d.split) for d in b]
            for x, y in zip(a, b, strict=True):
                assert x.corners.tobytes() == y.corners.tobytes() and x.p_world.tobytes() == y.p_world.tobytes()
    assert seen >= 3 * len(SCENE)


def test_buffers_follow_the_image_size():
    """Without a camera model the whole image is searched: images of another size get their own buffers."""
    det = SortingDetector()
    img = render(SCENE[:3])
    first = det.detect(img)
    half = det.detect(np.ascontiguousarray(img[:, 160:]))
    again = det.detect(img)
    assert [(d.label, d.center) for d in again] == [(d.label, d.center) for d in first]
    assert sorted(d.label for d in half) == sorted(d.label for d in SortingDetector().detect(img[:, 160:]))


def test_set_camera_redoes_the_region_only_for_another_camera():
    """A new mapping of the same camera and pose (as every frame brings) keeps the region and the plane; another
    pose, intrinsics or lens redoes them; no distortion is the same with four zeros as with five."""
    from .synth import K_SIM, T_OBS

    det = SortingDetector(camera=sim_view())
    roi, view = det.roi, det.view
    for same in (sim_view(T_OBS.copy()), sim_view(T_OBS.copy(), D=np.zeros(4))):
        det.set_camera(same)
        assert det.roi is roi and det.view is view
    moved = T_OBS.copy()
    moved[0, 3] += 0.01
    for other in (sim_view(moved), sim_view(K=K_SIM * [[1.01], [1.01], [1.0]]),
                  sim_view(D=np.array([-0.1, 0.0, 0.0, 0.0, 0.0]))):
        det.set_camera(other)
        assert det.view is not view and det.camera is other
        view = det.view


def test_frames_before_the_lab_tables_are_built_are_converted_with_the_same_detections(monkeypatch):
    """The tables are built on a thread of their own: a detector with a camera model answers at once, by
    cvtColor, while they are built (here held back until the test lets the build go on), then looks up."""
    release = threading.Event()
    real_build = lab_lookup._tables

    def held_build(boxes):
        assert release.wait(60)
        return real_build(boxes)

    monkeypatch.setattr(lab_lookup, "_builds", {})
    monkeypatch.setattr(lab_lookup, "_tables", held_build)
    det = SortingDetector(camera=sim_view())
    img = render(SCENE)
    before = det.detect(img)
    assert not det.wait_for_tables(timeout=0.01) and det._lookup is None  # converted: nothing looked up yet
    release.set()
    assert det.wait_for_tables(timeout=60)
    after = det.detect(img)
    assert det._lookup is not None
    assert len(before) == len(SCENE)
    assert [(d.label, d.center, d.yaw_deg, d.corners.tobytes()) for d in before] == \
        [(d.label, d.center, d.yaw_deg, d.corners.tobytes()) for d in after]
