import json

from armsight.bench.wire import run, sample_messages
from armsight.cli.main import main
from armsight.wire import deserialize, serialize


def test_a_small_run_reports_the_issue_keys_for_a_640x480_frame():
    out = run(repeat=3, with_rosbags=False)
    assert out["image_bytes"] == 921_664
    for key in ("image_serialize_ms_median", "image_deserialize_ms_median", "camera_info_serialize_us_median",
                "servo_states_deserialize_us_median", "objects_serialize_us_median"):
        assert out[key] > 0
    assert not any(k.startswith("rosbags_") for k in out)


def test_the_benched_messages_are_what_they_claim():
    msgs = sample_messages()
    assert (msgs["image"].height, msgs["image"].width, msgs["image"].encoding) == (480, 640, "bgr8")
    assert len(msgs["servo_states"].servo_state) == 6 and len(msgs["objects"].objects) == 9
    for msg in msgs.values():
        assert deserialize(serialize(msg), type(msg)) == msg


def test_the_command_prints_one_json_object(capsys):
    assert main(["bench", "wire", "--json", "--repeat", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["image_bytes"] == 921_664 and "rosbags_image_serialize_ms_median" in out
