import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel, distort_normalized, undistort_normalized

# The USB webcam of jetarm.md: strong barrel distortion.
USB_K = np.array([[521.889, 0.0, 339.687], [0.0, 525.090, 240.343], [0.0, 0.0, 1.0]])
USB_D = np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0])


def usb() -> CameraModel:
    return CameraModel(USB_K, USB_D, 640, 480)


def sim() -> CameraModel:
    return CameraModel.pinhole(450, 450, 320, 240, 640, 480)


def grid(cam: CameraModel, step: int = 20) -> np.ndarray:
    u, v = np.meshgrid(np.arange(0, cam.width, step, dtype=float), np.arange(0, cam.height, step, dtype=float))
    return np.stack([u.ravel(), v.ravel()], axis=1)


def test_pinhole_projection_by_hand():
    cam = sim()
    # (0.1, -0.05, 0.5) m: x/z = 0.2 -> u = 320 + 90; y/z = -0.1 -> v = 240 - 45
    assert cam.project([0.1, -0.05, 0.5]) == pytest.approx([410.0, 195.0])
    assert np.isnan(cam.project([0.0, 0.0, -1.0])).all()


@pytest.mark.parametrize("make", [sim, usb])
def test_project_unproject_round_trip(make):
    cam = make()
    uv = grid(cam)
    rays = cam.unproject(uv)
    assert np.allclose(rays[:, 2], 1.0)
    for depth in (0.1, 0.23, 2.0):
        assert np.abs(cam.project(rays * depth) - uv).max() < 1e-6
    unit = cam.unproject(uv, normalize=True)
    assert np.allclose(np.linalg.norm(unit, axis=1), 1.0)


def test_distortion_matches_opencv():
    import cv2

    cam = usb()
    rng = np.random.default_rng(1)
    p = np.column_stack([rng.uniform(-0.3, 0.3, 200), rng.uniform(-0.25, 0.25, 200), rng.uniform(0.2, 1.0, 200)])
    ours = cam.project(p)
    cv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), USB_K, USB_D)
    assert np.abs(ours - cv.reshape(-1, 2)).max() < 1e-9


@pytest.mark.parametrize("method", ["newton", "vendor"])
def test_undistort_inverts_distort(method):
    cam = usb()
    ideal = grid(cam)[::3] * 0.8 + np.array([64.0, 48.0])  # keep inside the model's well-behaved region
    observed = cam.distort_points(ideal)
    back = cam.undistort_points(observed, method=method)
    tol = 1e-8 if method == "newton" else 0.02  # the vendor stops at a squared residual of 1e-10 (~0.005 px)
    assert np.abs(back - ideal).max() < tol
    # and the other way round: distorting what was undistorted gives the observation back
    assert np.abs(cam.distort_points(cam.undistort_points(observed)) - observed).max() < 1e-8


def test_vendor_iteration_is_the_vendors_point_by_point():
    # The vendor's loop, transcribed (fixed step, stop when the squared residual < 1e-10, at most 100 steps).
    k1, k2, p1, p2, k3 = USB_D

    def vendor_one(xu, yu):
        x, y = xu, yu
        for _ in range(100):
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
            xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            dx, dy = xu - xd, yu - yd
            if dx * dx + dy * dy < 1e-10:
                break
            x += dx
            y += dy
        return x, y

    pts = np.array([[10.0, 12.0], [600.0, 50.0], [320.0, 240.0], [100.0, 400.0], [500.0, 300.0]])
    xy = (pts - [USB_K[0, 2], USB_K[1, 2]]) / [USB_K[0, 0], USB_K[1, 1]]
    want = np.array([vendor_one(*p) for p in xy])
    got = undistort_normalized(xy, USB_D, method="vendor")
    assert np.abs(got - want).max() < 1e-12  # same steps, same stopping point


def test_undistort_matches_opencv_iterative():
    import cv2

    cam = usb()
    uv = grid(cam, 40)[5:-5]
    ours = cam.undistort_points(uv)
    cv = cv2.undistortPoints(uv.reshape(-1, 1, 2), USB_K, USB_D, None, None, USB_K,
                             (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-14)).reshape(-1, 2)
    assert np.abs(ours - cv).max() < 1e-4


def test_zero_distortion_is_identity_and_rational_model():
    cam = sim()
    uv = grid(cam)
    assert np.array_equal(cam.undistort_points(uv), uv)
    assert np.array_equal(cam.distort_points(uv), uv)
    D8 = np.array([0.1, -0.02, 0.001, 0.0005, 0.003, 0.05, -0.01, 0.002])
    xy = np.random.default_rng(3).uniform(-0.4, 0.4, (50, 2))
    assert np.abs(undistort_normalized(distort_normalized(xy, D8), D8) - xy).max() < 1e-10


def test_intrinsics_and_the_distortion_model_name():
    cam = usb()
    assert cam.fx == pytest.approx(521.889) and cam.cy == pytest.approx(240.343) and cam.has_distortion
    assert cam.distortion_model == "plumb_bob" and cam.frame_id == "depth_cam_color_frame"
    assert CameraModel(USB_K, np.zeros(8), 640, 480).distortion_model == "rational_polynomial"


def test_scaled_keeps_the_field_of_view():
    cam = usb()
    half = cam.scaled(320, 240)
    assert (half.width, half.height) == (320, 240) and np.array_equal(half.D, cam.D)
    assert half.fx == pytest.approx(cam.fx / 2) and half.cx == pytest.approx(cam.cx / 2)
    assert half.fy == pytest.approx(cam.fy / 2) and half.cy == pytest.approx(cam.cy / 2)
    # a ray lands at the same place relative to the image in both
    ray = np.array([0.1, -0.05, 1.0])
    assert np.allclose(half.project(ray), cam.project(ray) * 0.5)
    assert cam.scaled(640, 480) is cam


def test_bad_intrinsics_raise():
    with pytest.raises(ConfigError, match="K"):
        CameraModel(np.eye(2), np.zeros(5), 640, 480)
    with pytest.raises(ConfigError, match="D"):
        CameraModel(USB_K, np.zeros(3), 640, 480)
    with pytest.raises(ConfigError, match="unknown undistortion method"):
        usb().undistort_points([[1.0, 2.0]], method="magic")
