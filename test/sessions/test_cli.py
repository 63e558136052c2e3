"""chatter_simulate's command line: exit codes, refusing to overwrite, the installed entry."""

from __future__ import annotations

import copy
import subprocess
from pathlib import Path

from ament_index_python.packages import get_package_prefix
from sessions_support import SHORT, write_manoeuvre

from chatter_monitor.cli.simulate import main


def test_bad_manoeuvre_is_exit_2_naming_file_and_key(tmp_path, capsys):
    data = copy.deepcopy(SHORT)
    data["waypoints"][1]["roll"] = "steep"
    path = write_manoeuvre(tmp_path, data)
    assert main([str(path), "--out", str(tmp_path / "bag")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err
    assert "'roll'" in err
    assert not (tmp_path / "bag").exists()


def test_bad_change_and_seed_are_exit_2(tmp_path, short_manoeuvre, capsys):
    out = str(tmp_path / "bag")
    assert main([str(short_manoeuvre), "--out", out, "--change", "c_q=3"]) == 2
    assert "--change 'c_q=3'" in capsys.readouterr().err
    assert main([str(short_manoeuvre), "--out", out, "--change", "c_s=x"]) == 2
    assert main([str(short_manoeuvre), "--out", out, "--change", "c_s=-1"]) == 2
    assert "c_s" in capsys.readouterr().err
    assert main([str(short_manoeuvre), "--out", out, "--seed", "-1"]) == 2
    assert main([str(short_manoeuvre), "--out", out, "--params", "nowhere.yaml"]) == 2
    assert "nowhere.yaml" in capsys.readouterr().err


def test_an_existing_output_is_refused_without_force(tmp_path, short_manoeuvre, short_bag,
                                                     capsys):
    before = (short_bag / "metadata.yaml").read_bytes()
    assert main([str(short_manoeuvre), "--out", str(short_bag), "--quiet"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (short_bag / "metadata.yaml").read_bytes() == before


def test_force_never_replaces_a_folder_that_is_not_a_bag(tmp_path, short_manoeuvre, capsys):
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine", encoding="utf-8")
    assert main([str(short_manoeuvre), "--out", str(folder), "--force", "--quiet"]) == 2
    assert "not a rosbag2 folder" in capsys.readouterr().err
    assert (folder / "keep.txt").read_text(encoding="utf-8") == "mine"


def test_installed_entry_point_runs_and_reports_bad_input(tmp_path):
    exe = Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor" / \
        "chatter_simulate"
    done = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 0
    assert "--out" in done.stdout
    assert "--force" in done.stdout
    done = subprocess.run([str(exe), str(tmp_path / "none.yaml"), "--out",
                           str(tmp_path / "bag")], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 2
    assert "none.yaml: cannot read manoeuvre file" in done.stderr
