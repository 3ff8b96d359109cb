"""Offscreen rendering of the MuJoCo iCub to MP4 / PNG (no ROS).

The OpenGL backend is chosen by MUJOCO_GL, which must be set before mujoco creates a context
(before the first Renderer): 'osmesa' renders on the CPU (Debian package ``libosmesa6``),
'egl' needs a GPU. `ensure_gl_backend()` sets MUJOCO_GL=osmesa when it is unset and no EGL
device is known to exist. At 320x240 osmesa takes ~70 ms per frame on this CPU, so render
at e.g. 25 fps of sim time (one frame every 4 control ticks of 10 ms).

The camera follows the base from the robot's right side: its lookat point is moved to the base
(x, y) every frame (fixed height), azimuth 90 deg, so a robot walking along +x moves to the right
of the image. Visible geom groups: 0 (floor), 1 (URDF meshes), 2 (green foot contact boxes);
group 3 (the collision meshes) is hidden. Creating the osmesa context costs ~2 s once.
"""
from __future__ import annotations

import os
from typing import Optional

import mujoco
import numpy as np


def ensure_gl_backend(default: str = 'osmesa') -> str:
    """Make mujoco.Renderer use MUJOCO_GL (set to `default` if unset and there is no DISPLAY).

    mujoco picks its GL backend when it is first imported; if that happened before MUJOCO_GL
    was set (e.g. another module imported mujoco first), the backend class used by
    mujoco.Renderer is swapped here for the osmesa / egl one. Returns the backend name.
    """
    if 'MUJOCO_GL' not in os.environ and not os.environ.get('DISPLAY'):
        os.environ['MUJOCO_GL'] = default
    want = os.environ.get('MUJOCO_GL', 'glfw').lower().strip()
    if want in ('osmesa', 'egl'):
        from mujoco.rendering.classic import gl_context as glc
        cur = getattr(glc, 'GLContext', None)
        if cur is None or want not in getattr(cur, '__module__', ''):
            if want == 'osmesa':
                from mujoco.osmesa import GLContext
            else:
                from mujoco.egl import GLContext
            glc.GLContext = GLContext
    return want


def osmesa_available() -> bool:
    """True if libOSMesa can be loaded (Debian: apt-get install libosmesa6)."""
    import ctypes.util
    for name in ('OSMesa', 'libOSMesa.so.8', 'libOSMesa.so'):
        try:
            ctypes.CDLL(ctypes.util.find_library(name) or name)
            return True
        except OSError:
            continue
    return False


class SideRenderer:
    """Renders frames of (model, data) from a side camera that follows the robot base."""

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240,
                 distance: float = 2.2, azimuth: float = 90.0, elevation: float = -12.0,
                 track_body: str = 'root_link', lookat_height: Optional[float] = 0.45):
        ensure_gl_backend()
        self.model = model
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        self.cam = cam
        self.track_body = model.body(track_body).id
        self.lookat_height = lookat_height
        self.opt = mujoco.MjvOption()  # default: groups 0-2 visible; 3 (collision meshes) hidden

    def frame(self, data: mujoco.MjData) -> np.ndarray:
        """RGB uint8 image (height, width, 3); the camera looks at the base (x, y) each frame."""
        p = data.xpos[self.track_body]
        self.cam.lookat[:] = [p[0], p[1], p[2] if self.lookat_height is None else
                              self.lookat_height]
        self.renderer.update_scene(data, camera=self.cam, scene_option=self.opt)
        return self.renderer.render().copy()

    def close(self):
        self.renderer.close()


class VideoWriter:
    """MP4 writer (imageio-ffmpeg, libx264, yuv420p) fed with frames of a SideRenderer."""

    def __init__(self, path: str, model: mujoco.MjModel, fps: float = 25.0, width: int = 320,
                 height: int = 240, **camera):
        import imageio.v2 as imageio
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.path, self.fps = path, fps
        self.renderer = SideRenderer(model, width, height, **camera)
        self.writer = imageio.get_writer(path, fps=fps, codec='libx264', quality=7,
                                         macro_block_size=8, pixelformat='yuv420p')
        self.frames = 0

    def add(self, data: mujoco.MjData) -> np.ndarray:
        img = self.renderer.frame(data)
        self.writer.append_data(img)
        self.frames += 1
        return img

    def close(self):
        self.writer.close()
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def save_png(path: str, model: mujoco.MjModel, data: mujoco.MjData, width: int = 640,
             height: int = 480, **camera) -> None:
    import imageio.v2 as imageio
    r = SideRenderer(model, width, height, **camera)
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        imageio.imwrite(path, r.frame(data))
    finally:
        r.close()
