#!/usr/bin/env python3
"""Send a velocity goal to a running graph. See `python scripts/send_goal.py --help`."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from dcm_walking.tools.send_goal import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main())
