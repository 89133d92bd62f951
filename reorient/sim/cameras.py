"""The scene's cameras, added with ``MjSpec``: a fixed RGB-D camera over the table and one on the
hand, configured like common tabletop depth sensors.

- ``overhead``: 1.40 m above the table top, 0.10 m in front of the robot base, looking down
  (image up = world +x, straight ahead). 848 x 480 px with a vertical field of view of 58 deg
  (87 deg across): an Intel RealSense D435's depth stream. It sees 2.7 x 1.6 m of table (world x
  from -0.68 to 0.88 m) at 3.3 mm a pixel: all of every object the sampler places (centres
  0.30-0.70 m from the base, ends up to 0.83 m), unless something is in the way. The arm is kept
  out of its view while it looks: :data:`reorient.sim.panda.LOOK_Q`.
- ``wrist``: on the hand, 5 cm behind the tcp's base and 6 cm to the side, looking along the
  fingers; vertical field of view 58 deg at 320 x 240 px (a RealSense D405-like short-range
  sensor on the hand).

MuJoCo's camera looks along its frame's -z, with +y up in the image and +x to the right; the
intrinsics follow from ``fovy`` and the resolution (square pixels, principal point at the
centre): :func:`reorient.perception.depth.intrinsics`.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: Camera name -> (width, height) [px].
CAMERA_RESOLUTION = {"overhead": (848, 480), "wrist": (320, 240)}
#: Vertical fields of view [deg].
CAMERA_FOVY = {"overhead": 58.0, "wrist": 58.0}
#: The overhead camera's height above the table top [m].
OVERHEAD_HEIGHT = 1.40
#: The overhead camera's position in front of the robot base (world x) [m].
OVERHEAD_X = 0.10


def add_cameras(spec: mujoco.MjSpec, table_z: float) -> None:
    """Add the ``overhead`` camera (world) and the ``wrist`` camera (on body ``hand``), in place,
    and an offscreen framebuffer large enough for both."""
    glob = spec.visual.global_
    glob.offwidth = max(glob.offwidth, *(w for w, _ in CAMERA_RESOLUTION.values()))
    glob.offheight = max(glob.offheight, *(h for _, h in CAMERA_RESOLUTION.values()))
    # Looking down: camera -z = world -z; image up (+y) = world +x; image right (+x) = world -y.
    spec.worldbody.add_camera(
        name="overhead",
        pos=[OVERHEAD_X, 0.0, table_z + OVERHEAD_HEIGHT],
        xyaxes=[0.0, -1.0, 0.0, 1.0, 0.0, 0.0],
        fovy=CAMERA_FOVY["overhead"],
        resolution=list(CAMERA_RESOLUTION["overhead"]),
    )
    # The hand frame has +z along the fingers: the camera's -z must point along hand +z.
    spec.body("hand").add_camera(
        name="wrist",
        pos=[0.06, 0.0, 0.05],
        xyaxes=[0.0, 1.0, 0.0, 1.0, 0.0, 0.0],  # x = hand y, y = hand x, so -z = hand +z
        fovy=CAMERA_FOVY["wrist"],
        resolution=list(CAMERA_RESOLUTION["wrist"]),
    )


def camera_pose(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> np.ndarray:
    """Pose ``X_WC`` of camera ``name`` in the current data, (4, 4)."""
    cam = model.camera(name).id
    X = np.eye(4)
    X[:3, :3] = data.cam_xmat[cam].reshape(3, 3)
    X[:3, 3] = data.cam_xpos[cam]
    return X
