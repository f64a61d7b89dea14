"""Small scenarios for the orchestrator tests, written as YAML the way a user would."""
from pathlib import Path

import yaml

ROBOT = str(Path(__file__).resolve().parent.parent.parent / "scenarios" / "robots" / "paper_3module.yaml")


def scenario(**changes) -> dict:
    sc = {
        "name": "test",
        "seed": 3,
        "duration": 0.05,
        "robot": ROBOT,
        "plant": {"variant": "rigid", "step": 1e-4},
        "rates": {"master": 1000, "slave": 10000},
        "trajectory": {"type": "quintic", "start": 0.0, "end": [0.0785, 0.157, 0.2355], "duration": 1.0},
    }
    for key, value in changes.items():
        node = sc
        parts = key.split("__")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return sc


def write(tmp_path, data, name="scenario.yaml") -> Path:
    path = Path(tmp_path) / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
