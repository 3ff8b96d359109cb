"""Where the project's data files are: the repository's folders, else the installed share/."""
from __future__ import annotations

import os

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))


def params_dir() -> str:
    """params/ (dcm_walking.yaml, variants/, gaits/) of the repository, or of the install."""
    d = os.path.join(REPO, 'params')
    if os.path.isdir(d):
        return d
    import sysconfig
    return os.path.join(sysconfig.get_paths()['data'], 'share', 'dcm_walking', 'params')
