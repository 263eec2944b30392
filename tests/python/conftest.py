"""Shared fixtures: the taskgeo command line the bindings are compared with.

CTest sets TASKGEO_CLI to the built `taskgeo` executable and PYTHONPATH to
the built module; run by hand, set them the same way (README).
"""
import json
import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs `taskgeo ARGS --json` and returns the parsed JSON."""
    exe = os.environ.get("TASKGEO_CLI")
    if not exe or not os.access(exe, os.X_OK):
        pytest.skip("TASKGEO_CLI does not name the taskgeo executable")

    def run(*args, json_output=True):
        cmd = [exe, *map(str, args)] + (["--json"] if json_output else [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(done.stderr.strip())
        return json.loads(done.stdout) if json_output else done.stdout

    return run
