from __future__ import annotations

import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.wire import deserialize, serialize
from armsight.wire.image import image_array, image_from_array
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.sensor_msgs import Image

RNG = np.random.default_rng(3)


@pytest.mark.parametrize("encoding,shape,dtype", [
    ("bgr8", (4, 5, 3), np.uint8), ("rgb8", (4, 5, 3), np.uint8), ("mono8", (4, 5), np.uint8),
    ("bgra8", (2, 3, 4), np.uint8), ("mono16", (4, 5), np.uint16),
])
def test_frames_survive_the_wire_as_views(encoding: str, shape: tuple[int, ...], dtype: type) -> None:
    frame = RNG.integers(0, np.iinfo(dtype).max, shape, dtype=dtype)
    msg = image_from_array(frame, encoding, stamp=1.5, frame_id="cam")
    assert (msg.height, msg.width, msg.step) == (shape[0], shape[1], frame.nbytes // shape[0])
    assert msg.header.stamp == Time(1, 500_000_000) and msg.header.frame_id == "cam"
    assert np.shares_memory(msg.data, frame)  # no copy building the message
    payload = serialize(msg)
    back = image_array(deserialize(payload, Image))
    assert back.shape == shape and np.array_equal(back, frame)
    assert np.shares_memory(back, np.frombuffer(payload, np.uint8))  # no copy reading it


def test_rows_padded_to_step_are_skipped_by_the_view() -> None:
    frame = RNG.integers(0, 255, (3, 4, 3), dtype=np.uint8)
    padded = np.zeros((3, 16), np.uint8)
    padded[:, :12] = frame.reshape(3, 12)
    msg = Image(height=3, width=4, encoding="rgb8", step=16, data=padded.tobytes())
    assert np.array_equal(image_array(msg), frame)


def test_bad_frames_and_encodings_raise_config_error() -> None:
    with pytest.raises(ConfigError, match="HxWx3"):
        image_from_array(np.zeros((4, 5), np.uint8), "bgr8")
    with pytest.raises(ConfigError, match="encoding"):
        image_from_array(np.zeros((4, 5), np.uint8), "yuv422")
    with pytest.raises(ConfigError, match="do not hold it"):
        image_array(Image(height=4, width=5, encoding="mono8", step=5, data=bytes(19)))
