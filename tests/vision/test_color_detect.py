import cv2
import numpy as np

from armsight.config.lab_config import load_lab_config
from armsight.vision.blob import normalize_yaw_deg
from armsight.vision.color_detect import blur_to_lab, color_mask, detect_color, detect_colors

RED = (40, 30, 180)  # BGR inside the vendor's red LAB box
BLUE = (180, 70, 20)


def _scene(rects, shape=(480, 640)):
    img = np.full(shape + (3,), 230, np.uint8)
    for (cx, cy), (w, h), ang, col in rects:
        pts = cv2.boxPoints(((cx, cy), (w, h), ang))
        cv2.fillConvexPoly(img, np.round(pts * 16).astype(np.int32), col, cv2.LINE_AA, shift=4)
    return img


def test_rotated_rectangle_gives_centre_and_angle():
    cfg = load_lab_config()
    for ang in (-40.0, -10.0, 0.0, 25.0, 44.0, 70.0):
        img = _scene([((321.5, 233.25), (80, 60), ang, RED)])
        res = detect_color(img, cfg["red"])
        b = res.blob
        assert b is not None
        assert abs(b.center[0] - 321.5) < 0.6 and abs(b.center[1] - 233.25) < 0.6
        assert abs(normalize_yaw_deg(b.yaw_deg - ang)) < 1.5
        assert -45.0 <= b.yaw_deg < 45.0
        assert abs(b.area - 80 * 60) < 0.06 * 80 * 60
        assert res.mask.shape == img.shape[:2] and res.mask.dtype == np.uint8


def test_area_gate_and_largest_only():
    cfg = load_lab_config()
    img = _scene([((100, 100), (30, 30), 0, RED), ((400, 300), (60, 60), 10, RED)])
    assert detect_color(img, cfg["red"], min_area=2000).blob.center[0] > 300  # the big one
    assert detect_color(img, cfg["red"], min_area=4000).blob is None  # largest fails: nothing
    assert detect_color(img, cfg["red"], min_area=0, max_area=2000).blobs == []
    both = detect_color(img, cfg["red"], min_area=500, max_area=7000, largest_only=False)
    assert len(both.blobs) == 2 and both.blobs[0].area > both.blobs[1].area


def test_erode_then_dilate_removes_speckle():
    cfg = load_lab_config()
    img = _scene([((300, 200), (50, 50), 0, RED)])
    img[50, 50] = RED
    mask = color_mask(blur_to_lab(img), cfg["red"])
    assert mask[50, 50] == 0 and mask[200, 300] == 255


def test_multi_colour_pass_equals_single_colour_calls():
    cfg = load_lab_config()
    img = _scene([((200, 200), (60, 50), 15, RED), ((450, 300), (70, 70), -30, BLUE)])
    many = detect_colors(img, cfg.select(["red", "green", "blue"]))
    for name in ("red", "green", "blue"):
        one = detect_color(img, cfg[name])
        assert np.array_equal(one.mask, many[name].mask)
        assert (one.blob is None) == (many[name].blob is None)
    assert many["green"].blob is None
    assert abs(many["blue"].blob.center[0] - 450) < 0.6


def test_mask_in_its_box_is_the_whole_mask():
    """color_mask_box: inside the box it returns the mask is color_mask's, outside it color_mask is zero; blobs
    at the image's edges and single noisy pixels included; no pixel in range gives no box."""
    from armsight.vision.color_detect import color_mask_box

    cfg = load_lab_config()
    rng = np.random.default_rng(2)
    img = _scene([((60.0, 50.0), (70, 40), 20.0, RED), ((600.0, 455.0), (90, 70), -30.0, RED),
                  ((300.0, 240.0), (60, 60), 0.0, BLUE)])
    img[300:340, 450:520] = RED  # hard edges along the rows and columns: the box's own edge rows are full
    noisy = img.copy()
    for x, y in rng.integers(0, (640, 480), size=(40, 2)):
        noisy[y, x] = RED
    lab_of = {"img": blur_to_lab(img), "noisy": blur_to_lab(noisy)}
    scratch, out = np.empty((480, 640), np.uint8), np.full((480, 640), 7, np.uint8)
    for lab in lab_of.values():
        for name in ("red", "blue", "green"):
            whole = color_mask(lab, cfg[name])
            box = color_mask_box(lab, cfg[name], scratch, out)
            if not whole.any():
                assert box is None or not out[box[1]:box[1] + box[3], box[0]:box[0] + box[2]].any()
                continue
            x, y, w, h = box
            assert np.array_equal(out[y:y + h, x:x + w], whole[y:y + h, x:x + w])
            inside = np.zeros_like(whole, bool)
            inside[y:y + h, x:x + w] = True
            assert not whole[~inside].any()
            if name == "blue":  # one blob: a box around it, not the frame
                assert w < 100 and h < 100
    # Thin pieces at the box's own edges, where an opening inside a tight box would see past them.
    lab = np.full((120, 160, 3), (200, 128, 128), np.uint8)
    inside_red = (100, 165, 170)
    lab[10:12, 20:60] = inside_red  # two rows thick: the opening removes it
    lab[30:60, 30:70] = inside_red
    lab[40:80, 158:160] = inside_red  # two columns at the image's right edge
    lab[119, 0:5] = inside_red
    whole = color_mask(lab, cfg["red"])
    out = np.full((120, 160), 7, np.uint8)
    x, y, w, h = color_mask_box(lab, cfg["red"], np.empty((120, 160), np.uint8), out)
    assert np.array_equal(out[y:y + h, x:x + w], whole[y:y + h, x:x + w])
    assert (x, y, x + w, y + h) == (0, 9, 160, 120) and not whole[10:12].any() and whole[30:60, 30:70].all()
    assert color_mask_box(blur_to_lab(np.full((40, 40, 3), 230, np.uint8)), cfg["red"],
                          np.empty((40, 40), np.uint8), np.empty((40, 40), np.uint8)) is None


def test_mask_from_the_grid_is_the_whole_mask():
    """FrameBuffers.color_mask_box (inRange on every third pixel first): inside its box the mask is color_mask's,
    outside it color_mask is zero, for every image size modulo 3; blobs, lines two pixels thick, 3x3 squares
    and single pixels, at the edges and corners and inside; no pixel kept by the opening gives no box."""
    from armsight.vision.color_detect import FrameBuffers

    cfg = load_lab_config()
    rng = np.random.default_rng(5)
    red_lab = np.array((100, 165, 170), np.uint8)
    boxes = 0
    for h in (30, 31, 32):
        for w in (45, 46, 47):
            buf = FrameBuffers.make(h, w)
            for trial in range(12):
                lab = np.full((h, w, 3), (200, 128, 128), np.uint8)
                for _ in range(int(rng.integers(0, 5))):
                    x0, y0 = int(rng.integers(-3, w)), int(rng.integers(-3, h))
                    sw, sh = [int(v) for v in rng.choice([1, 2, 3, 4, 9], size=2)]
                    lab[max(y0, 0):max(y0 + sh, 0), max(x0, 0):max(x0 + sw, 0)] = red_lab
                for x, y in rng.integers(0, (w, h), size=(int(rng.integers(0, 6)), 2)):
                    lab[y, x] = red_lab
                if trial == 0:  # a 3x3 square in every corner
                    for ys in (slice(0, 3), slice(h - 3, h)):
                        for xs in (slice(0, 3), slice(w - 3, w)):
                            lab[ys, xs] = red_lab
                np.copyto(buf.lab, lab)
                buf.sample()
                buf.mask.fill(7)
                whole = color_mask(lab, cfg["red"])
                box = buf.color_mask_box(cfg["red"])
                if box is None:
                    assert not whole.any()
                    continue
                boxes += 1
                x, y, bw, bh = box
                assert np.array_equal(buf.mask[y:y + bh, x:x + bw], whole[y:y + bh, x:x + bw])
                inside = np.zeros_like(whole, bool)
                inside[y:y + bh, x:x + bw] = True
                assert not whole[~inside].any()
    assert boxes > 50
    # Strips two pixels wide just past the grid pixels in range, between grid lines: the opening removes them,
    # and a box whose edge were on them would keep them (the erosion takes what lies past its edges as in range).
    buf = FrameBuffers.make(40, 46)
    assert buf.start == (0, 0)
    lab = np.full((40, 46, 3), (200, 128, 128), np.uint8)
    lab[9:18, 15:24] = red_lab  # grid columns 15..21, rows 9..15
    lab[21:30, 27:36] = red_lab  # grid columns 27..33, rows 21..27
    lab[20:29, 13:15] = red_lab  # left of column 15
    lab[6:15, 34:36] = red_lab  # right of column 33
    lab[7:9, 27:36] = red_lab  # above row 9
    lab[28:30, 14:23] = red_lab  # below row 27
    np.copyto(buf.lab, lab)
    buf.sample()
    whole = color_mask(lab, cfg["red"])
    x, y, bw, bh = buf.color_mask_box(cfg["red"])
    assert (x, y, x + bw, y + bh) == (12, 6, 37, 31)
    assert np.array_equal(buf.mask[y:y + bh, x:x + bw], whole[y:y + bh, x:x + bw])
    assert whole.sum() == 2 * 81 * 255
    # a frame's colours: the box is the blob's, not the frame
    img = _scene([((300.0, 240.0), (60, 60), 0.0, BLUE)])
    buf = FrameBuffers.make(480, 640)
    buf.blur_to_lab(img)
    buf.sample()
    x, y, bw, bh = buf.color_mask_box(cfg["blue"])
    assert bw < 100 and bh < 100
    assert np.array_equal(buf.mask[y:y + bh, x:x + bw], color_mask(blur_to_lab(img), cfg["blue"])[y:y + bh, x:x + bw])
    assert buf.color_mask_box(cfg["green"]) is None
