"""Files a learner leaves in the run directory beside the policy (pogrl/policy/files.py) and the metrics
(pogrl/learner/loggers.py): their names, and the summary's atomic write."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

METRICS_FILE = "metrics.jsonl"
SUMMARY_FILE = "summary.json"
CHECKPOINT_FILE = "checkpoint.pt"  # the learner's state (pogrl.learner.checkpoint writes it)
REPLAY_FILE = "replay.pt"  # the off-policy replay, when saved


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)
