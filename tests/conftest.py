import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
BIN = Path(sys.executable).parent


@pytest.fixture
def small_scene_dict():
    """A coarse Ti-6Al-4V single track that runs in seconds."""
    return {
        "material": "Ti6Al4V",
        "domain": {"size_um": [300, 160, 120], "cell_um": 10, "substrate_um": 80},
        "laser": {"power_W": 100, "radius_um": 40, "distribution": "gaussian", "speed_m_per_s": 1.0,
                  "absorptivity": 0.5},
        "scan": {"start_um": [60, 80], "length_um": 180},
        "physics": {"evaporation": False, "radiation": False, "convection": False},
        "numerics": {"t_end_us": 200, "checkpoint_every_us": 50},
    }


def run_cli(*args, cwd=None):
    import subprocess
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    return subprocess.run([str(BIN / "slmflow"), *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env)
