"""The ``fbm`` command line: --help is true, errors are clear and give a non-zero status."""

from __future__ import annotations

import pytest

from codegen.cli import build_parser, main


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for command in ("build-bridge", "generate", "new-model", "path-scan", "run-scan", "simulate", "report"):
        assert command in out


def test_every_command_has_a_handler():
    parser = build_parser()
    for command in ("build-bridge", "path-scan planar3", "generate planar3"):
        args = parser.parse_args(command.split())
        assert callable(args.run)


def test_unknown_model_gives_a_clear_error(capsys):
    assert main(["generate", "no_such_model"]) == 1
    assert "model file not found" in capsys.readouterr().err


def test_new_model_needs_a_urdf(capsys):
    with pytest.raises(SystemExit):
        main(["new-model", "arm"])
    assert "--urdf" in capsys.readouterr().err


def test_new_model_reports_a_missing_urdf(tmp_path, capsys):
    assert main(["new-model", "arm", "--urdf", str(tmp_path / "none.urdf"), "--into", str(tmp_path)]) == 1
    assert "URDF not found" in capsys.readouterr().err
    assert not (tmp_path / "arm").exists()


def test_a_model_without_scenarios_is_an_error(capsys):
    assert main(["simulate", "no_such_model"]) == 1
    assert "no scenario of a model 'no_such_model'" in capsys.readouterr().err
