"""Offscreen rendering to MP4 (skipped without libOSMesa when MUJOCO_GL is osmesa)."""
import os

import pytest

from sim_bridge.render import VideoWriter, osmesa_available
from sim_bridge.sim import IcubSim, default_sim_config

# the backend sim_bridge.render uses: MUJOCO_GL, or osmesa when there is no display
_BACKEND = os.environ.get('MUJOCO_GL') or ('glfw' if os.environ.get('DISPLAY') else 'osmesa')


@pytest.mark.skipif(_BACKEND == 'osmesa' and not osmesa_available(),
                    reason='MUJOCO_GL=osmesa but libOSMesa is missing '
                           '(Debian: apt-get install libosmesa6)')
def test_render_mp4(tmp_path):
    import imageio.v2 as imageio
    sim = IcubSim(default_sim_config())
    path = str(tmp_path / 'stand.mp4')
    with VideoWriter(path, sim.model, fps=25, width=320, height=240) as w:
        for _ in range(5):
            sim.step_control(0.04)
            img = w.add(sim.data)
    assert img.shape == (240, 320, 3) and img.std() > 5   # not a blank image
    assert w.frames == 5 and os.path.getsize(path) > 1000
    r = imageio.get_reader(path)
    n = sum(1 for _ in r)
    r.close()
    assert n == 5
