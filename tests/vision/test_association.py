from armsight.vision.association import IndexKeeper, Tracked, reorder


def test_same_label_within_20px_keeps_index():
    prev = [Tracked(0, "red", (100, 100)), Tracked(1, "blue", (200, 100)), Tracked(2, "red", (300, 100))]
    idx = reorder(prev, ["red", "red", "blue"], [(305, 102), (98, 99), (215, 100)])
    assert idx == [2, 0, 1]


def test_new_ones_take_lowest_free_index():
    prev = [Tracked(0, "red", (100, 100)), Tracked(2, "green", (300, 100))]
    # the red moved 30 px: no longer the same; green kept 2; the others take 0, then 1
    idx = reorder(prev, ["red", "green", "blue"], [(130, 100), (301, 100), (50, 50)])
    assert idx == [0, 2, 1]


def test_label_must_match_and_index_given_once():
    prev = [Tracked(0, "red", (100, 100))]
    assert reorder(prev, ["blue"], [(100, 100)]) == [0]  # new: lowest free, not a kept one
    assert reorder(prev, ["red", "red"], [(110, 100), (101, 100)]) == [1, 0]  # nearest keeps it


def test_keeper_over_frames():
    k = IndexKeeper()
    assert k.update(["red", "blue"], [(0, 0), (100, 0)]) == [0, 1]
    assert k.update(["blue"], [(105, 0)]) == [1]
    assert k.update(["green", "blue"], [(50, 50), (108, 0)]) == [0, 1]
