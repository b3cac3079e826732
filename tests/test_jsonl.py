import pytest

from torchrl_srl.jsonl import read_records


def test_records_are_read_leaving_out_a_last_line_still_being_written(tmp_path):
    path = tmp_path / "episodes.jsonl"
    path.write_text('{"episode": 0}\n\n{"episode": 1}\n{"epis')
    assert read_records(path) == [{"episode": 0}, {"episode": 1}]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"episode": 0}\n{"epis\n{"episode": 2}\n', "line 2: a damaged record"),
        ('{"episode": 0}\n{"epis\n', "line 2: a damaged record"),  # complete, yet garbage
        ('{"episode": 0}\n[1, 2]\n', "line 2: expected a JSON object per line"),
    ],
)
def test_a_damaged_line_is_named_by_file_and_line(tmp_path, text, message):
    path = tmp_path / "eval.jsonl"
    path.write_text(text)
    with pytest.raises(ValueError, match=f"{path}, {message}"):
        read_records(path)
