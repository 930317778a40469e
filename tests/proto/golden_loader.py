"""The golden-message module (`golden/make_golden.py`, a script rather than a package), loaded once."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

GOLDEN = Path(__file__).parent / "golden"


def load_golden() -> ModuleType:
    name = "pogrl_proto_golden"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, GOLDEN / "make_golden.py")
        assert spec is not None
        assert spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]
