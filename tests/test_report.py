"""Tables and figures of the report module."""

from forcelab.report.tables import markdown_table, write_table


def test_markdown_table_escapes_pipes_and_formats_floats(tmp_path):
    text = markdown_table(["RMS |f| [N]", "run"], [[1.23456, "a|b"], [2, "c"]])
    lines = text.splitlines()
    assert lines[0] == r"| RMS \|f\| [N] | run |"
    assert lines[2] == r"| 1.235 | a\|b |"
    assert all(line.replace(r"\|", "").count("|") == 3 for line in lines)
    csv_path, md_path = write_table(tmp_path / "t", ["a |x|", "b"], [[1.0, 2]])
    assert csv_path.read_text().splitlines() == ["a |x|,b", "1.0,2"]  # CSV keeps the raw text
    assert md_path.read_text() == markdown_table(["a |x|", "b"], [[1.0, 2]])
