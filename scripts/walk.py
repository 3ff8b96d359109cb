#!/usr/bin/env python3
"""Run the dcm_walking graph on the simulated iCub. See `python scripts/walk.py --help`."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from dcm_walking.tools.walk import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main())
