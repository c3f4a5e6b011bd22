import numpy as np
import pytest

from armsight.config.calibration_file import CalibrationConfig
from armsight.config.transform_file import R_WORLD_TAG_VENDOR, TransformConfig, read_transform
from armsight.geometry.axis_correction import AxisCorrection
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import (
    TableMapping,
    VendorTableMapping,
    extrinsic_plane_shift,
    pixel_length,
    pixel_to_world,
    ray_plane_intersection,
    vendor_calculate_pixel_length,
    vendor_pixels_to_world,
    world_to_pixel,
)
from armsight.geometry.transforms import invert_T, make_T, rot_x, rot_z
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

SIM = CameraModel.pinhole(450, 450, 320, 240, 640, 480)
# A camera 0.5 m above the table looking straight down: camera x = world -y, camera y = world -x.
T_DOWN = make_T(np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]), [0.2, 0.0, 0.5])


def test_ray_plane_hand_cases():
    # straight down from (0, 0, 1) onto z = 0
    assert ray_plane_intersection([0, 0, 1], [0, 0, -1], [0, 0, 0], [0, 0, 1]) == pytest.approx([0, 0, 0])
    # 45 degrees: from (0, 0, 1) along (1, 0, -1) meets z = 0.25 at x = 0.75
    assert ray_plane_intersection([0, 0, 1], [1, 0, -1], [0, 0, 0.25], [0, 0, 1]) == pytest.approx([0.75, 0, 0.25])
    # a tilted plane x + z = 1 from the origin along +x: x = 1
    assert ray_plane_intersection([0, 0, 0], [[1, 0, 0]], [1, 0, 0], [1, 0, 1])[0] == pytest.approx([1, 0, 0])
    # parallel, and behind the origin: NaN
    assert np.isnan(ray_plane_intersection([0, 0, 1], [1, 0, 0], [0, 0, 0], [0, 0, 1])).all()
    assert np.isnan(ray_plane_intersection([0, 0, 1], [0, 0, 1], [0, 0, 0], [0, 0, 1])).all()


def test_pixel_to_world_straight_down_by_hand():
    # centre pixel -> under the camera; 90 px right -> 0.1 m to the robot's right (world -y) at 0.5 m depth
    assert pixel_to_world([320, 240], SIM, T_DOWN) == pytest.approx([0.2, 0.0, 0.0])
    assert pixel_to_world([410, 240], SIM, T_DOWN) == pytest.approx([0.2, -0.1, 0.0])
    # 45 px up in the image (toward +x), onto the plane z = 0.05 (0.45 m from the camera): 0.045 m
    assert pixel_to_world([320, 195], SIM, T_DOWN, height=0.05) == pytest.approx([0.245, 0.0, 0.05])


def test_tilted_camera_by_hand():
    # Tilt the down-looking camera by 30 degrees about world y... instead rotate it about its own x by 30 deg
    # and check the principal ray meets the table at z / cos from the foot, at h * tan(30) away.
    T = T_DOWN @ make_T(rot_x(np.radians(30.0)), [0, 0, 0])
    hit = pixel_to_world([320, 240], SIM, T)
    # camera x axis is world -y, so rotating about it tilts the optical axis in the x-z plane
    assert hit[2] == pytest.approx(0.0)
    assert np.hypot(hit[0] - 0.2, hit[1]) == pytest.approx(0.5 * np.tan(np.radians(30.0)))


def test_pixel_to_world_is_the_ray_plane_intersection_and_nan_behind_the_camera():
    cam = CameraModel.pinhole(450.0, 450.0, 320.0, 240.0, 640, 480)
    T = camera_pose_pulses(JETARM.poses.observation, profile=JETARM)
    uv = np.random.default_rng(1).uniform([0, 0], [640, 480], size=(50, 2))
    rays = cam.unproject(uv) @ T[:3, :3].T
    for h in (0.0, 0.03, 0.1):
        expected = ray_plane_intersection(T[:3, 3], rays, [0.0, 0.0, h], [0.0, 0.0, 1.0])
        assert np.allclose(pixel_to_world(uv, cam, T, h), expected, atol=1e-12)
    # a plane above the camera is behind every downward ray
    assert np.isnan(pixel_to_world(uv, cam, T, 1.0)).all()


def test_round_trip_world_pixel_at_the_observation_pose():
    T = camera_pose_pulses(JETARM.poses.observation, profile=JETARM)
    usb = CameraModel(np.array([[521.889, 0, 339.687], [0, 525.090, 240.343], [0, 0, 1]]),
                      np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0]), 640, 480)
    for cam in (SIM, usb):
        rng = np.random.default_rng(0)
        p = np.column_stack([rng.uniform(0.11, 0.22, 100), rng.uniform(-0.07, 0.09, 100), np.full(100, 0.03)])
        uv = world_to_pixel(p, cam, T)
        back = TableMapping(cam, T).pixel_to_world(uv, 0.03)
        assert np.abs(back - p).max() < 1e-9


def test_pixel_length_straight_down():
    # 0.03 m at 0.5 m with f = 450: 27 px, in any horizontal direction
    assert pixel_length(0.03, SIM, T_DOWN, [0.2, 0, 0]) == pytest.approx(27.0)
    assert pixel_length(0.03, SIM, T_DOWN, [0.2, 0, 0.05], [1, 1, 0]) == pytest.approx(30.0)


def test_vendor_pixel_length_is_its_definition():
    T_cam_plane = invert_T(T_DOWN)  # plane frame = world; origin at 0.5 m but 0.2 m off-axis
    px = world_to_pixel(np.array([[0, 0, 0], [0, 0.09, 0]]), SIM, T_DOWN)
    assert vendor_calculate_pixel_length(0.09, SIM.K, T_cam_plane) == int(np.linalg.norm(px[1] - px[0]))


# ---- the vendor's method ---------------------------------------------------------------------------------

def vendor_reference(position, K, extristric, white_area_center, height, offset, scale):
    """The vendor's get_object_world_position (color sorting), transcribed with np.matrix as it is written."""
    tvec = np.array(extristric[:1]).reshape((3, 1))
    rmat = np.array(extristric[1:])
    tvec = tvec + np.dot(rmat, np.array([[0], [0], [height]]))  # extristric_plane_shift
    T = np.vstack((np.column_stack((rmat, tvec)), np.array([[0, 0, 0, 1]])))
    K = np.matrix(K)
    invK = K.I
    t, r = T[:3, 3], T[:3, :3]
    invR = np.matrix(r).I
    R_inv_T = np.dot(invR, np.matrix(t).T)
    coords = np.float64([position[0], position[1], 1.0]).reshape(3, 1)
    cam_point = np.dot(invK, coords)
    world_point = np.dot(invR, cam_point)
    s = R_inv_T[2][0] / world_point[2][0]
    world_pose = np.array(np.asmatrix(np.multiply(s, world_point)) - np.asmatrix(R_inv_T)).reshape(-1,)
    world_pose[0] = -world_pose[0]
    world_pose[1] = -world_pose[1]
    pos = np.asarray(white_area_center)[:3, 3] + world_pose
    pos[2] = height
    for i in range(3):
        pos[i] = pos[i] * scale[i] + offset[i]
    return pos


def vendor_like_transform() -> TransformConfig:
    # The vendor's own numbers: tag at (0.00005, 0.026, 0.2308) in the camera, slightly tilted
    R = rot_z(np.radians(90.0)) @ rot_x(np.radians(180.0 + 7.0))
    T_cam_tag = make_T(R, [0.00005, 0.026, 0.2308])
    return TransformConfig.from_tag_pose(T_cam_tag, [0.1655, 0.009, -0.0033])


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_vendor_method_gives_the_vendors_numbers():
    cal = CalibrationConfig(pixel=AxisCorrection(offset=[0.009, -0.006, 0.0], scale=[1.0, 0.97, 1.0]))
    tf = vendor_like_transform()
    m = VendorTableMapping(SIM, tf, cal)
    rng = np.random.default_rng(2)
    uv = np.column_stack([rng.uniform(100, 500, 50), rng.uniform(150, 450, 50)])
    for h in (0.0, 0.03, 0.04):
        ours = m.pixel_to_world(uv, h)
        ref = np.array([vendor_reference(p, SIM.K, tf.extristric, tf.white_area_pose_world, h,
                                         cal.pixel.offset, cal.pixel.scale) for p in uv])
        assert np.abs(ours - ref).max() < 1e-12
        assert np.abs(m.world_to_pixel(ours) - uv).max() < 1e-9


def test_vendor_method_agrees_with_the_exact_mapping_when_the_tag_is_on_the_table():
    T_wc = camera_pose_pulses(JETARM.poses.observation, profile=JETARM)
    T_wt = make_T(R_WORLD_TAG_VENDOR, [0.1655, 0.009, 0.0])
    tf = TransformConfig.from_tag_pose(invert_T(T_wc) @ T_wt, T_wt[:3, 3])
    assert np.allclose(tf.T_world_cam, T_wc)
    vendor, exact = VendorTableMapping(SIM, tf), TableMapping.from_transform(SIM, tf)
    uv = np.array([[120.0, 160.0], [320.0, 240.0], [480.0, 440.0]])
    assert np.abs(vendor.pixel_to_world(uv, 0.03) - exact.pixel_to_world(uv, 0.03)).max() < 1e-12
    # the plane shift is the height correction: without it a block top lands several mm off
    naive = exact.pixel_to_world(uv, 0.0)
    assert np.abs(naive[:, :2] - exact.pixel_to_world(uv, 0.03)[:, :2]).max() > 0.005


def test_vendor_usb_path_undistorts_with_the_vendor_iteration():
    usb = CameraModel(np.array([[521.889, 0, 339.687], [0, 525.090, 240.343], [0, 0, 1]]),
                      np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0]), 640, 480)
    tf = vendor_like_transform()
    uv = np.array([[200.0, 300.0], [400.0, 260.0]])
    got = VendorTableMapping(usb, tf).pixel_to_world(uv, 0.03)
    want = VendorTableMapping(usb.without_distortion(), tf).pixel_to_world(usb.undistort_points(uv, "vendor"), 0.03)
    assert np.array_equal(got, want)


def test_plane_shift_and_vendor_pixels_to_world():
    t, R = extrinsic_plane_shift([0.0, 0.0, 0.5], np.diag([1.0, -1.0, -1.0]), 0.1)
    assert t.ravel() == pytest.approx([0.0, 0.0, 0.4])  # the tag's z points at the camera: plane comes closer
    # through the principal point the ray meets the plane at its origin
    assert vendor_pixels_to_world([320, 240], SIM.K, make_T(R, t.ravel())) == pytest.approx([0, 0, 0], abs=1e-12)


def test_default_transform_is_the_observation_pose():
    tf = read_transform()
    assert np.allclose(tf.T_world_cam, camera_pose_pulses(JETARM.poses.observation, profile=JETARM), atol=1e-6)
    # the tag (work-area centre) is some 50 px below the image centre, as in the vendor's file
    u, v = TableMapping.from_transform(SIM, tf).world_to_pixel(tf.T_world_tag[:3, 3])
    assert abs(u - 320) < 25 and 40 < v - 240 < 65
