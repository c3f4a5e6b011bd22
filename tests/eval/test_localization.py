import pytest

from armsight.errors import ConfigError
from armsight.eval.localization import SEED_TRIES_EXTRA, SEED_TRIES_PER_SCENE, fitting_scenes, summary_line


def test_fitting_scenes_skips_a_layout_that_does_not_fit_and_stops_at_the_count():
    opened = []

    def open_scene(scenario):
        opened.append(scenario.seed)
        if scenario.seed == 101:
            raise ConfigError("does not fit", key="blocks", value=6)
        return f"world {scenario.seed}"

    got = list(fitting_scenes(3, 6, 100, True, "realistic", open_scene))
    assert [(s.seed, w) for s, w in got] == [(100, "world 100"), (102, "world 102"), (103, "world 103")]
    assert opened == [100, 101, 102, 103]  # nothing opened past the last scene asked for
    s = got[0][0]
    assert (s.blocks, s.realism, s.light_variation, s.shade_variation, s.sensor_noise, s.overview_camera) == \
        (6, "realistic", True, True, True, False)


def test_fitting_scenes_without_variation():
    (s, _), = fitting_scenes(1, 4, 7000, False, "nominal", lambda sc: None)
    assert not (s.light_variation or s.shade_variation or s.sensor_noise)


def test_fitting_scenes_a_bad_block_count_fails_at_once():
    with pytest.raises(ConfigError, match="blocks"):
        next(fitting_scenes(1, 13, 7000, True, "nominal", lambda sc: pytest.fail("opened a scene")))


def test_fitting_scenes_gives_up_when_nothing_fits():
    tries = []

    def never_fits(scenario):
        tries.append(scenario.seed)
        raise ConfigError("does not fit", key="blocks", value=6)

    with pytest.raises(ConfigError, match="only 0 of the first"):
        list(fitting_scenes(2, 6, 0, True, "nominal", never_fits))
    assert tries == list(range(SEED_TRIES_PER_SCENE * 2 + SEED_TRIES_EXTRA))


def test_the_summary_line_of_a_plain_run():
    res = {"blocks": 18, "scenes": 3, "median_err_mm": 0.135, "p95_err_mm": 0.328, "max_err_mm": 0.373,
           "naive_median_err_mm": 6.189, "vendor_median_err_mm": 0.13}
    assert summary_line(res) == ("18 blocks in 3 scenes: median 0.135 mm, p95 0.328 mm, max 0.373 mm; without the "
                                 "height correction median 6.189 mm; the vendor's method median 0.13 mm")


def test_the_summary_line_of_a_calibrated_run_names_each_stage():
    # The calibrated run has no naive or vendor figures: the line gives the stages' medians instead.
    res = {"blocks": 12, "scenes": 2, "median_err_mm": 0.698, "p95_err_mm": 1.064, "max_err_mm": 1.18,
           "stages": {"uncalibrated": {"median_err_mm": 8.379}, "colors": {"median_err_mm": 0.698}}}
    assert summary_line(res) == ("12 blocks in 2 scenes: median 0.698 mm, p95 1.064 mm, max 1.18 mm; median by "
                                 "stage: uncalibrated 8.379 mm, colors 0.698 mm")
