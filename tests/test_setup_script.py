"""./rths setup: a failing step stops with a message naming the step and the failing command."""

import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_failing_setup_step_names_step_and_command(tmp_path):
    req = tmp_path / "requirements.txt"
    req.write_text("this is not a requirement ===\n")  # pip refuses it at once, no network needed
    env = {**os.environ, "RTHS_VENV": str(tmp_path / "venv"), "RTHS_REQUIREMENTS": str(req)}
    proc = subprocess.run([str(ROOT / "rths"), "setup"], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode != 0
    assert "setup step 'pip install' FAILED" in proc.stderr
    assert "command:" in proc.stderr and "pip install" in proc.stderr
    assert "setup complete" not in proc.stderr + proc.stdout


def test_second_setup_is_a_no_op():
    proc = subprocess.run([str(ROOT / "rths"), "setup"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "setup complete" in proc.stderr
    assert "colcon build" not in proc.stderr and "installing" not in proc.stderr
