import pytest

from armsight.config.servo_offsets_file import read_servo_offsets, write_servo_offsets
from armsight.errors import ConfigError


def test_round_trip(tmp_path):
    p = write_servo_offsets(tmp_path / "servo_offsets.yaml", {2: -3, 1: 5}, extra={"estimate": {1: -5.2}})
    assert read_servo_offsets(p) == {1: 5, 2: -3}
    assert p.read_text().startswith("# armsight calibrate servos")


@pytest.mark.parametrize("text, key", [("deviation: 3\n", "deviation"), ("deviation: {1: 2.5}\n", "deviation.1"),
                                       ("deviation: {1: 400}\n", "deviation.1"), ("other: 1\n", "deviation"),
                                       ("deviation: {x: 1}\n", "deviation.x")])
def test_bad_files_name_the_key(tmp_path, text, key):
    p = tmp_path / "servo_offsets.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_servo_offsets(p)
    assert key in str(e.value)
