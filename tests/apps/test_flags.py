"""An app's flags come from its settings dataclass (armsight.apps.flags)."""

import argparse
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from armsight.apps import app_names, color_sorting, flags, load_app, path_planning, positioning_clamp
from armsight.apps.flags import FlagContext, derived, flag
from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.robot.profile_registry import get_profile


def _pair(text):
    return flags.floats(text, 2, "--pair")


@dataclass(frozen=True)
class Demo:
    count: int = flag(3, "how many", check=flags.at_least(1))
    ratio: float = flag(0.5, "a fraction")
    where: Path | None = flag(None, "a file")
    mode: str = flag("a", "a or b", choices=("a", "b"))
    pair: tuple[float, float] = flag((1.0, 2.0), "X,Y", parse=_pair)
    tags: tuple[str, ...] = flag(default_factory=tuple, help="repeatable", repeat=True, name="--tag",
                                 parse=lambda items: tuple(items))
    total: float = derived(0.0)

    def resolve(self, ctx: FlagContext) -> "Demo":
        return replace(self, total=self.count * self.ratio + sum(self.pair))


def parse(argv, cls=Demo):
    return flags.from_args(cls, flags.parser_for(cls).parse_args(argv))


def test_each_field_is_one_flag_with_its_type_default_and_help():
    parser = flags.parser_for(Demo)
    options = {a.option_strings[0]: a for a in parser._actions if a.option_strings and a.dest != "help"}
    assert sorted(options) == ["--count", "--mode", "--pair", "--ratio", "--tag", "--where"]  # not total
    # Numbers are checked by armsight.validate.Number (finite, named): its kind is the field's type.
    assert options["--count"].type.kind is int and options["--count"].default == 3
    assert options["--ratio"].type.kind is float and options["--where"].type is Path
    assert options["--mode"].choices == ("a", "b")
    assert options["--count"].help == "how many"


def test_settings_come_back_from_the_parsed_flags_and_are_resolved():
    d = parse([])
    assert d == Demo(count=3, ratio=0.5, where=None, mode="a", pair=(1.0, 2.0), tags=(), total=4.5)
    d = parse(["--count", "4", "--ratio", "0.25", "--where", "x.yaml", "--mode", "b", "--pair", "5,6",
               "--tag", "p", "--tag", "q"])
    assert (d.count, d.ratio, d.where, d.mode, d.pair, d.tags) == (4, 0.25, Path("x.yaml"), "b", (5.0, 6.0),
                                                                   ("p", "q"))
    assert d.total == pytest.approx(12.0)


def test_bad_values_raise_config_error_naming_the_flag():
    with pytest.raises(ConfigError, match="--count"):
        parse(["--count", "0"])
    with pytest.raises(ConfigError, match="--pair"):
        parse(["--pair", "1,2,3"])
    with pytest.raises(ConfigError, match="--count"):  # not an int: one line naming the flag
        parse(["--count", "many"])
    with pytest.raises(ConfigError, match="--ratio"):
        parse(["--ratio", "nan"])


def test_a_composite_field_without_a_parser_is_refused():
    @dataclass(frozen=True)
    class Bad:
        xy: tuple[float, float] = flag((0.0, 0.0), "X,Y")

    with pytest.raises(TypeError, match="parse"):
        flags.parser_for(Bad)


def _run_parser(name):
    from armsight.cli.run import app_parser

    return app_parser(load_app(name))


@pytest.mark.parametrize("name", app_names())
def test_every_flag_of_every_app_has_help(name):
    parser = _run_parser(name)
    options = [a for a in parser._actions if a.option_strings]
    assert len(options) > 5  # the common flags at least
    for a in options:
        assert a.help and a.help != argparse.SUPPRESS and a.help.strip(), (name, a.option_strings)


def _app_settings(name, argv):
    spec = load_app(name)
    return flags.from_args(spec.settings_type, _run_parser(name).parse_args(argv))


def test_composite_flags_keep_their_spelling():
    s = _app_settings("color_sorting", ["--targets", "red,tag1,red", "--place", "red=0.1,0.15,0.015",
                                        "--place", "tag1=0.05,0.2,0.015"])
    assert s.targets == ("red", "tag1")
    assert s.places["red"] == (0.1, 0.15, 0.015) and s.places["tag1"] == (0.05, 0.2, 0.015)
    assert s.places["green"] == default_catalogue()["green"].place
    p = _app_settings("path_planning", ["--target", "0.15,0.02,0.04,85"])
    assert (p.position, p.pitch) == ((0.15, 0.02, 0.04), 85.0)
    assert _app_settings("kcf_tracking", ["--roi", "10,20,30,40"]).roi == (10, 20, 30, 40)
    c = _app_settings("positioning_clamp", ["--color", "tag2", "--stable-frames", "4"])
    assert (c.targets, c.stable_frames, c.max_blocks, c.idle_timeout) == (("tag2",), 4, 1, 3.0)


def test_settings_built_in_code_match_the_command_lines_defaults():
    for module, name in ((color_sorting, "color_sorting"), (positioning_clamp, "positioning_clamp"),
                         (path_planning, "path_planning")):
        in_code = flags.resolve(module.Settings(), FlagContext(profile=get_profile("jetarm")))
        from_cli = _app_settings(name, [])
        assert replace(in_code, **_no_table(in_code)) == replace(from_cli, **_no_table(from_cli)), name


def _no_table(s):
    return {"table": None} if hasattr(s, "table") else {}


def test_the_eval_builds_the_sorting_settings_without_a_command_line():
    from armsight.eval.sorting import _app_settings as eval_settings

    spec, s = eval_settings(get_profile("jetarm"))
    assert spec.name == "color_sorting" and isinstance(s, color_sorting.Settings)
    assert s.table is not None and s.targets == default_catalogue().labels
    assert s.places == default_catalogue().place_positions
