"""The names a run config and the CLI choose between, importable without torch (`--help` lists them)."""

from __future__ import annotations

from typing import Literal

ObsMode = Literal["full", "partial", "guided"]
GuidedMode = Literal["act", "relabel"]
View = Literal["partial", "full"]  # the view a trained policy acts on at test time
ExportFormat = Literal["onnx", "torchscript"]
