"""Entity ids and GIDs of a session."""

import threading

from armsight.transport.zenoh.ids import EntityIds, gid_for


def test_gids_are_16_bytes_and_differ_by_key():
    a = gid_for("@ros2_lv/0/a1/0/1/MP/%/%/n/%t/std_msgs::msg::dds_::Bool_/h/::,10:,:,:,,")
    b = gid_for("@ros2_lv/0/b2/0/1/MP/%/%/n/%t/std_msgs::msg::dds_::Bool_/h/::,10:,:,:,,")
    assert len(a) == len(b) == 16 and a != b
    assert gid_for("x") == gid_for("x")


def test_entity_ids_are_unique_across_threads():
    ids = EntityIds()
    got: list[int] = []
    lock = threading.Lock()

    def take():
        mine = [ids.next() for _ in range(500)]
        with lock:
            got.extend(mine)

    threads = [threading.Thread(target=take) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(got) == list(range(2000))
