import pytest

from armsight.config.lab_config import (
    LabRange,
    default_lab_config_path,
    dump_lab_config,
    load_lab_config,
    save_lab_config,
)
from armsight.errors import ConfigError

VENDOR = {
    "red": ((9, 146, 146), (160, 187, 207)),
    "green": ((72, 49, 128), (203, 113, 197)),
    "blue": ((11, 115, 46), (172, 178, 117)),
    "black": ((0, 30, 92), (86, 187, 196)),
    "white": ((111, 100, 100), (255, 155, 155)),
    "yellow": ((195, 110, 146), (255, 177, 184)),
}


def test_default_file_carries_vendor_values():
    cfg = load_lab_config()
    assert cfg.names == list(VENDOR)
    for name, (lo, hi) in VENDOR.items():
        assert cfg[name].lower == lo and cfg[name].upper == hi


def test_default_file_round_trips_byte_for_byte(tmp_path):
    cfg = load_lab_config()
    out = tmp_path / "lab_config.yaml"
    save_lab_config(cfg, out)
    assert out.read_text() == default_lab_config_path().read_text()


def test_edited_range_round_trips_and_keeps_other_keys(tmp_path):
    src = tmp_path / "in.yaml"
    src.write_text("/**:\n  ros__parameters:\n    use_sim_time: false\n    color_range_list:\n"
                   "      red:\n        min: [1, 2, 3]\n        max: [4, 5, 6]\n")
    cfg = load_lab_config(src).with_range(LabRange("purple", (10, 150, 60), (200, 190, 120)))
    out = tmp_path / "out.yaml"
    save_lab_config(cfg, out)
    back = load_lab_config(out)
    assert back.names == ["red", "purple"]
    assert back["purple"] == LabRange("purple", (10, 150, 60), (200, 190, 120))
    assert "use_sim_time: false" in out.read_text()
    assert "min: [10, 150, 60]" in dump_lab_config(back)


def test_unknown_colour_lists_the_known_ones():
    with pytest.raises(ConfigError) as e:
        load_lab_config().get("purple")
    msg = str(e.value)
    assert "purple" in msg and all(n in msg for n in VENDOR)


@pytest.mark.parametrize("body, key", [
    ("foo: 1\n", "/**"),
    ("/**:\n  other: 1\n", "ros__parameters"),
    ("/**:\n  ros__parameters:\n    color_range_list: {}\n", "color_range_list"),
    ("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        max: [1, 2, 3]\n", "red.min"),
    ("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        min: [1, 2]\n        max: [1, 2, 3]\n",
     "red.min"),
    ("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        min: [1, 2, 3]\n        max: [1, 2, 300]\n",
     "red.max"),
    ("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        min: [1, 2, x]\n        max: [1, 2, 3]\n",
     "red.min"),
    ("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        min: [9, 2, 3]\n        max: [1, 2, 3]\n",
     "red"),
])
def test_bad_files_name_file_and_key(tmp_path, body, key):
    p = tmp_path / "bad.yaml"
    p.write_text(body)
    with pytest.raises(ConfigError) as e:
        load_lab_config(p)
    assert e.value.file == str(p)
    assert key in (e.value.key or "")
    assert str(p) in str(e.value)


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_lab_config(tmp_path / "missing.yaml")
    p = tmp_path / "broken.yaml"
    p.write_text("/**: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_lab_config(p)
