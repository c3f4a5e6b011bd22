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
