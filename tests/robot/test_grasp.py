"""Grasp selection on synthetic detections: a camera looking straight down at 1 mm per pixel, image up (-v)
pointing along world +x and image right (+u) along world -y, so every footprint's extent can be worked out by
hand (3 cm cubes are 30 px squares)."""

from dataclasses import dataclass, replace

import numpy as np
import pytest

from armsight.robot.grasp import (
    FINGER_WIDTH_M,
    GraspRules,
    avoided,
    choose_grasp,
    fingers_clear_own_block,
    footprints,
    free_grasp,
    least_touching_grasp,
    roomiest_grasp,
    world_yaw_of_image_direction,
)

S = 0.001  # metres per pixel
U0, V0, X0 = 320.0, 240.0, 0.2  # the pixel above world (X0, 0)
NARROW = (367, 400, 417)
RULES = GraspRules(footprints(NARROW), block_size=0.03)


class DownTable:
    def pixel_to_world(self, uv, height=0.03):
        uv = np.asarray(uv, dtype=float)
        single = uv.ndim == 1
        uv = uv.reshape(-1, 2)
        out = np.column_stack([X0 - (uv[:, 1] - V0) * S, -(uv[:, 0] - U0) * S, np.full(len(uv), height)])
        return out[0] if single else out

    def pixel_length(self, length, at):
        return length / S


@dataclass(frozen=True)
class Block:
    center_px: tuple[float, float]
    angle_deg: float
    corners_px: tuple[tuple[float, float], ...]
    position: tuple[float, float, float]


def block(du: float, dv: float, angle: float = 0.0) -> Block:
    """A 30 px cube top centred (du, dv) pixels from the reference pixel, turned ``angle`` in the image."""
    u, v = U0 + du, V0 + dv
    a = np.radians(angle)
    axes = 15.0 * np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    corners = [(u + sx * axes[0, 0] + sy * axes[1, 0], v + sx * axes[0, 1] + sy * axes[1, 1])
               for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    x, y, _ = DownTable().pixel_to_world([u, v])
    return Block((u, v), angle, tuple(corners), (float(x), float(y), 0.015))


def expected_yaw(image_angle_deg: float) -> float:
    """World yaw of an image direction under DownTable: (du, dv) -> (dx, dy) = (-dv, -du)."""
    a = np.radians(image_angle_deg)
    return float(np.degrees(np.arctan2(-np.cos(a), -np.sin(a))))


def same_yaw(a: float, b: float) -> bool:
    return abs((a - b + 180.0) % 360.0 - 180.0) < 1e-6


def test_footprints_go_from_wide_open_to_the_narrowest_opening():
    fps = footprints(NARROW)
    assert [f.open_pulse for f in fps] == [None, *NARROW]
    assert [f.along_m for f in fps] == sorted((f.along_m for f in fps), reverse=True)
    assert all(f.across_m == FINGER_WIDTH_M for f in fps)
    with pytest.raises(ValueError):
        footprints(NARROW[:2])


def test_world_yaw_of_image_direction_follows_the_mapping():
    t = DownTable()
    assert same_yaw(world_yaw_of_image_direction(t, (U0, V0), 0.0, 0.03), -90.0)  # image right: world -y
    assert same_yaw(world_yaw_of_image_direction(t, (U0, V0), -90.0, 0.03), 0.0)  # image up: world +x
    assert same_yaw(world_yaw_of_image_direction(t, (U0, V0), 90.0, 0.03), 180.0)


def test_a_lone_block_gets_the_first_footprint_at_its_own_angle():
    b = block(0, 0, angle=10.0)
    g = free_grasp(b, [b], DownTable(), RULES)
    assert g is not None
    assert g.footprint == (0.09, FINGER_WIDTH_M) and g.open_pulse is None and g.offset == (0.0, 0.0)
    assert same_yaw(g.finger_yaw, expected_yaw(10.0))
    assert same_yaw(g.finger_yaw, -100.0)


def test_a_neighbour_across_one_axis_turns_the_grasp_90_degrees():
    # The neighbour's near face is 35 px away along +u: the 90 px footprint along u reaches 45 px.
    b, n = block(0, 0), block(50, 0)
    g = free_grasp(b, [b, n], DownTable(), RULES)
    assert g is not None
    assert g.footprint[0] == 0.09 and g.open_pulse is None
    assert same_yaw(g.finger_yaw, expected_yaw(90.0))  # fingers close along the image's v: world x
    assert same_yaw(g.finger_yaw, 180.0)


def test_close_neighbours_on_both_axes_need_a_narrower_opening():
    # Near faces 30 px away along +u and +v: 45 and 31 px half-lengths reach them (turned or slid too),
    # the 0.054 m footprint (27 px) does not.
    b = block(0, 0)
    g = free_grasp(b, [b, block(45, 0), block(0, 45)], DownTable(), RULES)
    assert g is not None
    assert g.footprint == (0.054, FINGER_WIDTH_M) and g.open_pulse == NARROW[1]
    assert same_yaw(g.finger_yaw, expected_yaw(0.0)) and g.offset == (0.0, 0.0)


def test_a_neighbour_off_a_corner_is_avoided_by_sliding_the_grasp():
    # One neighbour overlaps the wide footprint's end corner (v 10..12 px), another blocks the turn to 90:
    # slid 4 px towards -v (world +x) the footprint clears both.
    b = block(0, 0)
    g = free_grasp(b, [b, block(50, 25), block(0, 50)], DownTable(), RULES)
    assert g is not None
    assert g.footprint[0] == 0.09 and g.open_pulse is None
    assert same_yaw(g.finger_yaw, expected_yaw(0.0))
    assert g.offset == pytest.approx((0.004, 0.0), abs=1e-9)


def hemmed() -> tuple[Block, list[Block]]:
    # Gaps of 6 px along u and 3 px along v: the narrowest footprint (25 px half-length) reaches both.
    b = block(0, 0)
    return b, [b, block(36, 0), block(-36, 0), block(0, 33), block(0, -33)]


def test_a_hemmed_in_block_has_no_free_grasp_and_the_fallback_touches_least():
    b, objects = hemmed()
    t = DownTable()
    assert free_grasp(b, objects, t, RULES) is None
    area, g = least_touching_grasp(b, objects, t, RULES)
    # Along u it overlaps 4 px x 24 px of each u neighbour; along v it would overlap 7 px x 24 px of each.
    assert area == pytest.approx(2 * 4 * 24, rel=1e-3)
    assert g.footprint == (0.05, FINGER_WIDTH_M) and g.open_pulse == NARROW[2]
    assert same_yaw(g.finger_yaw, expected_yaw(0.0))


def test_choose_grasp_takes_the_block_nearest_the_arm_first():
    t = DownTable()
    far, near = block(0, -100), block(40, 100)  # world x 0.3 and 0.1
    choice = choose_grasp([(0, far), (1, near)], [far, near], t, RULES)
    assert choice.key == 1 and not choice.forced and choice.blocked == ()
    assert choice.grasp == free_grasp(near, [far, near], t, RULES)


def test_choose_grasp_skips_a_hemmed_block_and_forces_only_when_told():
    b, objects = hemmed()
    t = DownTable()
    lone = block(0, -150)  # far from the arm, but free
    objects = [*objects, lone]
    choice = choose_grasp([(3, b), (7, lone)], objects, t, RULES)
    assert choice.key == 7 and choice.blocked == (3,)
    stuck = choose_grasp([(3, b)], objects, t, RULES)
    assert stuck.key is None and stuck.grasp is None and stuck.blocked == (3,)
    forced = choose_grasp([(3, b)], objects, t, RULES, force_when_hemmed=True)
    assert forced.key == 3 and forced.forced
    assert forced.grasp == least_touching_grasp(b, objects, t, RULES)[1]


def test_through_the_simulated_cameras_mapping_the_fingers_close_along_the_blocks_world_edge():
    from tests.vision.synth import sim_view

    mapping = sim_view()  # a geometry TableMapping: the wrist camera at the observation pose
    x, y, yaw = 0.15, 0.02, 25.0
    top = np.array([x, y, 0.03])
    edge = np.array([np.cos(np.radians(yaw)), np.sin(np.radians(yaw)), 0.0])
    pc, pe = mapping.world_to_pixel(np.stack([top, top + 0.015 * edge]))
    angle = float(np.degrees(np.arctan2(pe[1] - pc[1], pe[0] - pc[0])))
    b = Block((float(pc[0]), float(pc[1])), angle, (), (x, y, 0.015))
    g = free_grasp(b, [b], mapping, RULES)
    assert g is not None and same_yaw(g.finger_yaw, yaw)
    turned = free_grasp(b, [b, block_at(mapping, x + 0.05 * edge[0], y + 0.05 * edge[1], yaw)], mapping, RULES)
    # Turned 90 degrees in the image (the vendor's rule): across the edge on the table, give or take the
    # perspective's skew away from the image centre.
    assert turned is not None and turned.footprint[0] == 0.09
    assert abs((turned.finger_yaw - yaw) % 180.0 - 90.0) < 2.0


def block_at(mapping, x, y, yaw):
    """A cube top through a real mapping: its corners projected from the world."""
    a = np.radians(yaw)
    u, v = np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])
    c = np.array([x, y, 0.03])
    world = [c + 0.015 * (sx * u + sy * v) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    px = mapping.world_to_pixel(np.stack([c, *world]))
    return Block((float(px[0, 0]), float(px[0, 1])), 0.0, tuple(map(tuple, px[1:].tolist())), (x, y, 0.015))


def test_a_turned_grasp_needs_an_opening_that_clears_the_blocks_own_corners():
    # Turned 8 degrees off its faces a 30 px cube reaches 15 (cos 8 + sin 8) = 16.9 px along the closing axis:
    # the 3.4 cm opening (17 px to each pad) lands on its corners, the 4 cm one clears them.
    b = block(0, 0)
    t = DownTable()
    narrowest, four_cm = footprints(NARROW)[-1], footprints(NARROW)[1]
    centre = np.array(b.center_px)
    top = np.array([*b.position[:2], 0.03])
    assert fingers_clear_own_block(b, centre, 0.0, narrowest, t, top)
    assert not fingers_clear_own_block(b, centre, 8.0, narrowest, t, top)
    assert fingers_clear_own_block(b, centre, 8.0, four_cm, t, top)


def test_a_hemmed_block_with_one_tight_side_is_gripped_off_centre():
    # A 9 px gap on the +u side, 3 px gaps along v: no free grasp. Closing along u, the fingers slide
    # towards -u (world +y) so that the tight side's pad gets 1.5 mm each side, which a centred one lacks.
    b = block(0, 0)
    objects = [b, block(39, 0), block(0, 33), block(0, -33)]
    t = DownTable()
    assert free_grasp(b, objects, t, RULES) is None
    room, g = roomiest_grasp(b, objects, t, RULES)
    assert room == pytest.approx(0.0015, abs=1e-9)
    assert same_yaw(g.finger_yaw, expected_yaw(0.0)) or same_yaw(g.finger_yaw, expected_yaw(180.0))
    assert g.offset[1] > 0.0 and g.offset[0] == pytest.approx(0.0, abs=1e-9)
    forced = choose_grasp([(3, b)], objects, t, RULES, force_when_hemmed=True)
    assert forced.forced and forced.grasp == g


def test_with_a_margin_the_grasp_with_room_to_spare_comes_before_the_one_that_only_just_clears():
    # The neighbour's near face 46 px off along +u: the wide footprint (45 px) clears it by 1 mm, grown by
    # a 2 mm margin it does not; closing along v (the 90 degree turn) it clears by far more.
    b, n = block(0, 0), block(61, 0)
    t = DownTable()
    tight = free_grasp(b, [b, n], t, RULES)
    assert tight is not None and same_yaw(tight.finger_yaw, expected_yaw(0.0)) and tight.open_pulse is None
    roomy = free_grasp(b, [b, n], t, replace(RULES, margin_m=0.002))
    assert roomy is not None and same_yaw(roomy.finger_yaw, expected_yaw(90.0)) and roomy.open_pulse is None
    # Boxed in on four sides, a narrower opening has the margin; closer still, none has it and the one that
    # only just clears (the narrowest, 25 px half-length, 1 px off the near faces) is still taken.
    boxed = [b, *(block(du, dv) for du, dv in ((61, 0), (-61, 0), (0, 61), (0, -61)))]
    narrower = free_grasp(b, boxed, t, replace(RULES, margin_m=0.002))
    assert narrower is not None and narrower.open_pulse == NARROW[0]
    close = [b, *(block(du, dv) for du, dv in ((41, 0), (-41, 0), (0, 41), (0, -41)))]
    snug = free_grasp(b, close, t, replace(RULES, margin_m=0.002))
    assert snug is not None and snug == free_grasp(b, close, t, RULES) and snug.open_pulse == NARROW[2]


def test_a_grasp_that_met_something_rules_out_its_axis_at_its_opening_and_wider():
    b = block(0, 0)
    t = DownTable()
    first = free_grasp(b, [b], t, RULES)
    assert first is not None and first.open_pulse is None
    second = free_grasp(b, [b], t, RULES, avoid=[first])
    assert second is not None and second.open_pulse is None
    assert abs((second.finger_yaw - first.finger_yaw) % 180.0 - 90.0) < 1e-6  # the other axis
    third = free_grasp(b, [b], t, RULES, avoid=[first, second])
    assert third is not None and third.open_pulse == NARROW[0]  # narrower, on either axis
    assert avoided(first, [replace(first, finger_yaw=first.finger_yaw + 180.0 + 15.0)])
    assert not avoided(third, [first]) and avoided(first, [third])


def test_choose_grasp_passes_each_blocks_avoided_grasps():
    t = DownTable()
    b = block(0, 0)
    plain = choose_grasp([(4, b)], [b], t, RULES)
    other = choose_grasp([(4, b)], [b], t, RULES, avoid={4: (plain.grasp,)})
    assert other.key == 4 and other.grasp == free_grasp(b, [b], t, RULES, avoid=[plain.grasp])
    assert other.grasp != plain.grasp
    # Hemmed in: the forced grasp leaves out the avoided one when another exists.
    hb, objects = hemmed()
    forced = choose_grasp([(3, hb)], objects, t, RULES, force_when_hemmed=True)
    again = choose_grasp([(3, hb)], objects, t, RULES, force_when_hemmed=True, avoid={3: (forced.grasp,)})
    assert again.forced and again.grasp is not None and not avoided(again.grasp, [forced.grasp])
