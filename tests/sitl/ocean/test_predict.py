"""The prediction command line: figures for a shipped environment, one-line errors."""

from __future__ import annotations

from sitl.ocean.predict import main


def test_prints_the_prediction(capsys):
    assert main(["coastal_survey", "--distance", "1000"]) == 0
    out = capsys.readouterr().out
    assert "2-D RMS error" in out
    assert "% of distance" in out


def test_bad_input_is_one_line(capsys, tmp_path):
    assert main([str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    assert err.count("\n") == 1
    assert main(["coastal_survey", "--speed", "0"]) == 2
    empty = tmp_path / "empty.toml"
    empty.write_text("", encoding="utf-8")
    assert main([str(empty)]) == 2
    assert "no [sensors]" in capsys.readouterr().err
