import cv2
import numpy as np
import pytest

from armsight.config.lab_config import LabRange, load_lab_config
from armsight.vision.color_detect import FrameBuffers, blur_to_lab, color_mask
from armsight.vision.lab_lookup import MAX_BOXES, LookupBuffers, colour_index, lab_tables

pytestmark = pytest.mark.skipif(not np.little_endian, reason="the colour index reads BGRA pixels as little-endian")


def _ranges():
    cfg = load_lab_config()
    return [cfg[n] for n in ("red", "green", "blue")]


def _every_colour_lab() -> tuple[np.ndarray, np.ndarray]:
    """Every BGR colour (index order) in a layout unlike the tables' slices (one image 4096 wide) and its LAB."""
    i = np.arange(1 << 24, dtype=np.uint32)
    bgr = np.stack([i & 255, (i >> 8) & 255, i >> 16], axis=-1).astype(np.uint8).reshape(4096, 4096, 3)
    return bgr, cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB)


def test_tables_hold_the_conversion_of_every_colour():
    """L and every box's membership of all 2^24 colours are what cvtColor and inRange give on an image of them."""
    ranges = _ranges()
    t = lab_tables(ranges)
    assert t.entries.dtype == np.dtype("<u2") and t.entries.shape == (1 << 24,)
    _, lab = _every_colour_lab()
    b = t.entries.view(np.uint8).reshape(-1, 2)
    assert np.array_equal(b[:, 0], lab[..., 0].reshape(-1))
    for k, r in enumerate(ranges):
        inside = cv2.inRange(lab, r.lower_array, r.upper_array).reshape(-1) > 0
        assert np.array_equal((b[:, 1] >> k) & 1 == 1, inside)
    assert not (b[:, 1] >> len(ranges)).any()
    # kept by value: the same boxes under other names are the same tables
    assert lab_tables([LabRange(f"x{k}", r.lower, r.upper) for k, r in enumerate(ranges)]) is t


def test_more_than_eight_boxes_use_wider_entries_and_too_many_none():
    boxes = [LabRange(f"c{k}", (0, 0, 0), (255, 255, 10 * k + 5)) for k in range(10)]
    t = lab_tables(boxes)
    assert t.entries.dtype == np.dtype("<u4")
    _, lab = _every_colour_lab()
    b = t.entries.view(np.uint8).reshape(-1, 4)
    assert np.array_equal(b[:, 0], lab[..., 0].reshape(-1))
    for k in (0, 7, 8, 9):
        inside = lab[..., 2].reshape(-1) <= 10 * k + 5
        assert np.array_equal((b[:, 1 + k // 8] >> (k % 8)) & 1 == 1, inside)
    assert not b[:, 3].any()
    assert lab_tables([LabRange(f"c{k}", (0, 0, 0), (255, 255, 255)) for k in range(MAX_BOXES + 1)]) is None


def test_colour_index_reads_r_g_b_from_a_bgra_pixel():
    rng = np.random.default_rng(2)
    bgr = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    out = np.empty((5, 7), np.intp)
    got = colour_index(cv2.cvtColor(bgr, cv2.COLOR_BGR2BGRA), out)
    b, g, r = (bgr[..., c].astype(np.intp) for c in range(3))
    assert got is out and np.array_equal(out, r << 16 | g << 8 | b)


def test_looked_up_masks_and_lightness_are_the_converted_ones():
    """LookupBuffers against FrameBuffers on noisy frames with blobs, lines and single pixels of every colour, at
    every region size modulo 3: the same L (the tags' image), the same boxes and the same masks in them."""
    ranges = _ranges()
    tables = lab_tables(ranges)
    rng = np.random.default_rng(8)
    colours = [(40, 30, 180), (60, 170, 40), (180, 70, 20)]  # BGR in red, green, blue
    found = 0
    for h in (60, 61, 62):
        for w in (75, 76, 77):
            look, conv = LookupBuffers.make(h, w, tables), FrameBuffers.make(h, w)
            for _ in range(4):
                img = np.clip(rng.normal(215, 20, (h, w, 3)), 0, 255).astype(np.uint8)
                for _ in range(int(rng.integers(0, 7))):
                    x0, y0 = int(rng.integers(-3, w)), int(rng.integers(-3, h))
                    sw, sh = [int(v) for v in rng.choice([1, 2, 3, 5, 12], size=2)]
                    img[max(y0, 0):max(y0 + sh, 0), max(x0, 0):max(x0 + sw, 0)] = colours[int(rng.integers(0, 3))]
                look.load(img)
                lab = conv.blur_to_lab(img)
                conv.sample()
                assert np.array_equal(look.gray, lab[..., 0])
                for k, r in enumerate(ranges):
                    box, want = look.color_mask_box(k), conv.color_mask_box(r)
                    assert box == want
                    if box is None:
                        assert not color_mask(blur_to_lab(img), r).any()
                        continue
                    found += 1
                    x, y, bw, bh = box
                    assert np.array_equal(look.mask[y:y + bh, x:x + bw], conv.mask[y:y + bh, x:x + bw])
    assert found > 40
