from __future__ import annotations

import pytest

from armsight.errors import ConfigError
from armsight.wire.idl import ARRAY, SCALAR, SEQUENCE, FieldType, parse_message, parse_service, parse_type


@pytest.mark.parametrize("text,want", [
    ("uint8", FieldType("uint8")),
    ("float64[9]", FieldType("float64", ARRAY, 9)),
    ("float64[]", FieldType("float64", SEQUENCE, 0)),
    ("int32[<=4]", FieldType("int32", SEQUENCE, 4)),
    ("string<=10", FieldType("string", SCALAR, 0, 10)),
    ("string<=10[2]", FieldType("string", ARRAY, 2, 10)),
    ("Header", FieldType("pkg_a/msg/Header")),            # same package
    ("std_msgs/Header", FieldType("std_msgs/msg/Header")),
    ("std_msgs/Header[]", FieldType("std_msgs/msg/Header", SEQUENCE)),
])
def test_types(text: str, want: FieldType) -> None:
    assert parse_type(text, "pkg_a") == want


@pytest.mark.parametrize("text", ["uint8[0]", "uint8<=3", "wstring", "std_msgs/msg/x/Header", "float64[abc]",
                                  "std_msgs/header"])
def test_bad_types(text: str) -> None:
    with pytest.raises(ConfigError):
        parse_type(text, "pkg_a")


def test_fields_constants_defaults_and_comments() -> None:
    spec = parse_message("pkg_a/msg/Thing", """
# a comment line
uint8 LOW=1    # trailing comment
uint8 HIGH = 2
string GREETING="hi # not a comment"
float64 F=-1.5e3
bool ON=true
int32 x 7       # with a default
Other[] others
string name
""")
    assert [(c.name, c.value) for c in spec.constants] == [
        ("LOW", 1), ("HIGH", 2), ("GREETING", "hi # not a comment"), ("F", -1500.0), ("ON", True)]
    assert [(f.name, f.type.base, f.default) for f in spec.fields] == [
        ("x", "int32", "7"), ("others", "pkg_a/msg/Other", None), ("name", "string", None)]
    assert spec.nested_types() == ["pkg_a/msg/Other"]


def test_an_empty_message_has_one_placeholder_byte_on_the_wire() -> None:
    spec = parse_message("pkg_a/msg/Nothing", "# nothing\n")
    assert spec.fields == ()
    assert [(f.name, f.type.base) for f in spec.wire_fields] == [("structure_needs_at_least_one_member", "uint8")]


@pytest.mark.parametrize("text,what", [
    ("int32 X_y", "lower_snake_case"),
    ("int32 a\nint32 a", "twice"),
    ("int32[] A=1", "constant"),
    ("int32 lower=1", "UPPER_CASE"),
    ("int32 A=abc", "not a int32"),
])
def test_bad_lines_name_the_line(text: str, what: str) -> None:
    with pytest.raises(ConfigError, match=what) as e:
        parse_message("pkg_a/msg/Bad", text)
    assert "pkg_a/msg/Bad line" in str(e.value)


def test_services_split_at_the_separator() -> None:
    spec = parse_service("pkg_a/srv/Do", "int32 a\n---\nbool ok\n")
    assert spec.request.name == "pkg_a/srv/Do_Request" and [f.name for f in spec.request.fields] == ["a"]
    assert spec.response.name == "pkg_a/srv/Do_Response" and [f.name for f in spec.response.fields] == ["ok"]
    with pytest.raises(ConfigError, match="'---'"):
        parse_service("pkg_a/srv/Do", "int32 a\n")
    with pytest.raises(ConfigError):
        parse_service("pkg_a/msg/Do", "---\n")
