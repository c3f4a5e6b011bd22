"""Every window an app shows is an Image topic it declares; nothing is published (or drawn) for nobody, and
--out's PNGs come from subscribing like any other client."""

import importlib
import pkgutil

import cv2
import numpy as np
import pytest

import armsight.apps as apps_pkg
from armsight.apps import load_app
from armsight.bringup.launch import RunOptions, run_app
from armsight.graph.messages import Image
from tests.bringup.fake_world import fake_world, test_image


def _app_classes():
    from armsight.apps.base import App

    for mod in pkgutil.iter_modules(apps_pkg.__path__):
        module = importlib.import_module(f"armsight.apps.{mod.name}")
        for value in vars(module).values():
            if isinstance(value, type) and issubclass(value, App) and value.__module__ == module.__name__:
                yield value


@pytest.mark.parametrize("cls", list(_app_classes()), ids=lambda c: c.__name__)
def test_the_video_window_is_a_declared_window(cls):
    names = [w.name for w in cls.WINDOWS]
    assert len(names) == len(set(names))
    if cls.video_window is not None and cls.WINDOWS:
        assert cls.video_window in names


def _settings(spec):
    from armsight.apps import flags
    from armsight.cli.run import app_parser

    return flags.from_args(spec.settings_type, app_parser(spec).parse_args([]))


def test_course_names_and_private_names():
    world = fake_world(frames=3, arm=False)
    res = run_app(load_app("color_recognition"), _settings(load_app("color_recognition")), world,
                  RunOptions(duration=1.0, quiet=True, has_arm=False))
    assert res.app.window_topics() == {"BGR": "/color_detection/BGR",
                                       "result_image": "/color_detection/result_image"}


def test_out_subscribes_and_writes_every_window(tmp_path):
    world = fake_world(frames=3, arm=False)
    spec = load_app("color_threshold")
    res = run_app(spec, _settings(spec), world, RunOptions(duration=1.0, out=tmp_path, quiet=True,
                                                                 has_arm=False))
    assert {p.name for p in tmp_path.glob("*.png")} == {"BGR.png", "lab_image.png", "mask.png", "result_image.png"}
    assert np.array_equal(cv2.imread(str(tmp_path / "BGR.png")), test_image())
    assert cv2.imread(str(tmp_path / "mask.png"), cv2.IMREAD_UNCHANGED).ndim == 2
    assert set(res.windows) == {"BGR", "lab_image", "mask", "result_image"}


def test_nothing_is_published_for_nobody():
    world = fake_world(frames=3, arm=False)
    spec = load_app("color_recognition")
    published: list[str] = []

    def create(graph, ctx, s):
        app = spec.create(graph, ctx, s)
        original = graph.transport.publish

        def counting(pub, msg):
            if isinstance(msg, Image) and pub.topic != "/depth_cam/rgb/image_raw":
                published.append(pub.topic)
            original(pub, msg)

        graph.transport.publish = counting
        return app

    from dataclasses import replace

    res = run_app(replace(spec, create=create), _settings(spec), world,
                  RunOptions(duration=1.0, quiet=True, has_arm=False))
    assert res.app.frames == 3
    assert published == []
