import pytest

from bubble_render.frames import expand_template, parse_frame_range


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1-48x2", list(range(1, 49, 2))),
        ("1-48:2", list(range(1, 49, 2))),
        ("3", [3]),
        ("4, 2-3 ,3", [2, 3, 4]),
        ("1-48", list(range(1, 49))),
    ],
)
def test_frame_ranges(text, expected):
    assert parse_frame_range(text, 48) == expected


@pytest.mark.parametrize("text", ["", "a-b", "5-2", "1-4x0", "1--3", "-1", "1" * 5000])
def test_bad_frame_ranges_are_refused(text):
    with pytest.raises(ValueError, match=r"frame range|empty") as refusal:
        parse_frame_range(text, 48)
    assert len(str(refusal.value)) < 120  # a hostile item is quoted shortened


@pytest.mark.parametrize("text", ["0", "47-49", "1-1000000000", "5,1-999999999x2"])
def test_ranges_reaching_outside_the_sequence_are_refused_unexpanded(text):
    with pytest.raises(ValueError, match=r"outside 1-48 \(frames.count\)"):
        parse_frame_range(text, 48)


def test_templates_pad_to_the_number_of_hashes():
    assert expand_template("a.##.b", 3) == "a.03.b"
    assert expand_template("a.%05d", 42) == "a.00042"
