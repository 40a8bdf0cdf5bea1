"""The ``ultra_lite.cli`` package: one module per command group, all registered; the console
script of pyproject.toml and ``python -m ultra_lite.cli`` are the same command."""

import importlib
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import ultra_lite.cli as cli

ROOT = Path(__file__).resolve().parents[1]


def test_every_command_module_is_registered():
    modules = {p.stem for p in Path(cli.__file__).parent.glob("*.py")} - {"__init__", "__main__"}
    assert {m.rsplit(".", 1)[1] for m in cli.COMMAND_MODULES} == modules
    for name in cli.COMMAND_MODULES:
        assert callable(importlib.import_module(name).register), name


def test_the_console_script_is_cli_main():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, func = scripts["ultra-lite"].split(":")
    assert getattr(importlib.import_module(module), func) is cli.main


def test_python_dash_m_runs_the_command():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-m", "ultra_lite.cli", "--help"], capture_output=True, text=True, env=env,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    for command in ("demo", "bench", "train", "transfer", "evaluate", "reproduce", "report", "view", "figures",
                    "pretrain-encoder", "skills"):
        assert command in r.stdout
    bad = subprocess.run([sys.executable, "-m", "ultra_lite.cli", "no-such-command"], capture_output=True,
                         text=True, env=env, cwd=ROOT, timeout=120)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
