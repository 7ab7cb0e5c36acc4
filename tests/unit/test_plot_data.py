"""The plots' git-tracked copies: the columns drawn, in the order given, at six digits."""

from __future__ import annotations

from pathlib import Path

from granular_impact.manuscript import plot_data


def test_the_copy_holds_the_columns_drawn_at_six_significant_digits(tmp_path: Path) -> None:
    src = tmp_path / "run.csv"
    src.write_text("t_s,z_cm,quality\n-0.003389158512,1.415728675,ok\n0.5,12345678.9,ok\n")
    out = tmp_path / "plots" / "run.csv"
    assert plot_data.main([str(src), str(out), "z_cm", "t_s"]) == 0
    assert out.read_text() == "z_cm,t_s\n1.41573,-0.00338916\n1.23457e+07,0.5\n"


def test_a_column_the_source_lacks_is_one_line_naming_it(tmp_path: Path, capsys) -> None:
    src = tmp_path / "run.csv"
    src.write_text("t_s,z_cm\n0,1\n")
    out = tmp_path / "out.csv"
    assert plot_data.main([str(src), str(out), "t_s", "a_m_s2"]) == plot_data.REFUSED
    assert capsys.readouterr().err == f"plot_data: {src}: no column a_m_s2 (a plot draws it)\n"
    assert not out.exists()
