"""The alignment tests share their synthetic relief (tests/alignment/relief.py); with
pytest's importlib mode the folder is put on the path here so that they can import it."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
