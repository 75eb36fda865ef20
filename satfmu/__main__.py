"""``python -m satfmu``: the ``satfmu`` command (satfmu/cli.py)."""
import sys

from satfmu.cli import main

sys.exit(main())
