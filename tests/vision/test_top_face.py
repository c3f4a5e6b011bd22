import numpy as np

from armsight.vision.top_face import PlaneView, square_corners, top_support

from .synth import cube_corners, project, sim_view

USB_D = np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0])


def test_plane_view_round_trip_with_and_without_distortion():
    xy = np.array([[0.11, 0.08], [0.2, -0.07], [0.1655, 0.009]])
    for D in (None, USB_D):
        v = PlaneView.make(sim_view(D=D), 0.03)
        assert np.allclose(v.to_plane(v.to_image(xy)), xy, atol=1e-9)
    plain = PlaneView.make(sim_view(), 0.03)
    want = project(np.column_stack([xy, np.full(3, 0.03)]))
    assert np.allclose(plain.to_image(xy), want, atol=1e-9)


def test_support_inversion_recovers_the_top_square_from_the_whole_silhouette():
    v = PlaneView.make(sim_view(), 0.03)
    for x, y, yaw in [(0.12, 0.07, 30.0), (0.21, -0.06, -10.0)]:
        # every corner of the cube, seen by the camera, mapped onto the top plane: the silhouette's hull
        px = project(cube_corners(x, y, yaw))
        outline = v.to_plane(px)
        top = square_corners((x, y), np.radians(yaw), 0.03)
        want = top_support(top, v, extruded=False)
        assert np.allclose(top_support(outline, v, extruded=True), want, atol=1e-9)
        # the raw outline reaches further toward the camera than the top face does
        assert (top_support(outline, v, extruded=False) >= want - 1e-12).all()


def test_expand_chain_gives_back_every_pixel_of_the_outline():
    """findContours' compressed outlines (runs kept as their ends) expand to the full ones, for blobs with
    straight, diagonal and ragged edges, one-pixel spurs and single pixels."""
    import cv2

    from armsight.vision.top_face import expand_chain

    rng = np.random.default_rng(5)
    mask = np.zeros((120, 160), np.uint8)
    cv2.rectangle(mask, (5, 5), (30, 20), 255, -1)
    cv2.fillConvexPoly(mask, np.array([[60, 10], [90, 40], [60, 70], [30, 40]], np.int32), 255)
    cv2.line(mask, (100, 10), (140, 30), 255, 1)
    mask[80:118, 5:150] = (rng.random((38, 145)) > 0.6) * 255
    mask[3, 150] = 255
    full, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    simple, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    assert len(full) == len(simple) > 10
    assert sum(len(s) < len(f) for f, s in zip(full, simple, strict=True)) > 5
    for f, s in zip(full, simple, strict=True):
        e = expand_chain(s)
        assert e.dtype == f.dtype and np.array_equal(e, f.reshape(-1, 2))


def test_plane_view_maps_as_the_table_mapping_does():
    """to_plane and to_image (their own steps for a lens without distortion) give the table mapping's numbers
    exactly, with and without distortion, and NaN for rays that miss the plane as it does."""
    from armsight.geometry.table_mapping import world_to_pixel

    rng = np.random.default_rng(4)
    px = rng.uniform((0, 0), (640, 480), size=(50, 2))
    xy = rng.uniform((0.08, -0.1), (0.25, 0.1), size=(50, 2))
    for D in (None, USB_D):
        v = PlaneView.make(sim_view(D=D), 0.03)
        m = v.mapping
        assert np.array_equal(v.to_plane(px), m.pixel_to_world(px, 0.03)[:, :2])
        assert np.array_equal(v.to_image(xy), world_to_pixel(np.column_stack([xy, np.full(50, 0.03)]), m.camera,
                                                                m.T_world_cam))
        # above the camera: no ray goes up to the plane
        high = PlaneView.make(m, float(m.T_world_cam[2, 3]) + 0.1)
        assert np.isnan(high.to_plane(px)).all() and np.isnan(m.pixel_to_world(px, high.height)).all()


def test_squares_of_many_outlines_are_their_fits():
    """fit_many_squares: the centres and yaws of fit_many's fits, outline after outline, and their counts (a
    touching pair among single blocks)."""
    import cv2

    from armsight.config.lab_config import load_lab_config
    from armsight.vision.color_detect import blur_to_lab, color_mask
    from armsight.vision.top_face import TopFaceFitter

    from .synth import render
    from .synth import sim_view as view_of

    a = np.radians(20.0 - 90.0)
    scene = [("blue", 0.21, 0.065, 40.0), ("blue", 0.15, -0.005, 20.0),
             ("blue", 0.15 + 0.0302 * np.cos(a), -0.005 + 0.0302 * np.sin(a), 20.0), ("blue", 0.12, -0.06, -5.0)]
    mask = color_mask(blur_to_lab(render(scene)), load_lab_config()["blue"])
    outlines = [c.reshape(-1, 2) for c in cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[0]]
    v = PlaneView.make(view_of(), 0.03)
    fitter = TopFaceFitter(0.03, pair_gap=0.0002)
    fits = fitter.fit_many(outlines, v, compressed=True)
    centres, yaws, counts = fitter.fit_many_squares(outlines, v, compressed=True)
    assert counts == [f.count for f in fits] and sorted(counts) == [1, 1, 2]
    assert np.array_equal(centres, np.concatenate([f.centers for f in fits]))
    assert np.array_equal(yaws, np.concatenate([f.yaws for f in fits]))
