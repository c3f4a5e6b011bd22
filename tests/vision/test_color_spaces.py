import cv2
import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.vision.color_spaces import SPACES, color_space_panel, convert, panel, to_bgr


def _img():
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)


def test_conversions_match_opencv():
    img = _img()
    assert np.array_equal(convert(img, "LAB"), cv2.cvtColor(img, cv2.COLOR_BGR2LAB))
    assert np.array_equal(convert(img, "HSV"), cv2.cvtColor(img, cv2.COLOR_BGR2HSV))
    assert np.array_equal(convert(img, "RGB"), img[:, :, ::-1])
    assert convert(img, "GRAY").shape == (48, 64)
    assert convert(img, "BGR") is img
    assert np.array_equal(to_bgr(convert(img, "RGB"), "RGB"), img)


def test_unknown_space():
    with pytest.raises(ConfigError, match="HSL"):
        convert(_img(), "HSL")


def test_panel_grid_and_labels():
    img = _img()
    p = color_space_panel(img, columns=3)
    assert p.shape == (2 * 48, 3 * 64, 3)
    # tile 0 is the image itself except where the label is drawn
    assert np.array_equal(p[30:48, :, :][:, :64], img[30:48])
    unlabeled = panel([img, img], None, columns=2)
    labeled = panel([img, img], ["A", "B"], columns=2)
    assert not np.array_equal(unlabeled, labeled)
    assert len(SPACES) == 6
