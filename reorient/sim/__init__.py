"""The simulation: the Panda as an ``MjSpec`` and its slippage variant, scenes on the table,
random fallen poses, scene files, and the robot's clearance above the table.
"""

from reorient.sim.clearance import (
    CLEARANCE_EVERY,
    DISTAL_BODIES,
    HAND_BODIES,
    body_collision_geoms,
    geom_lowest_z,
    hand_lowest_z,
    robot_lowest_points,
)
from reorient.sim.panda import (
    ARM_JOINTS,
    FINGER_JOINTS,
    FINGER_OPEN,
    HOME_Q,
    SLIP_JOINTS,
    TCP_OFFSET,
    add_slippage_joints,
    arm_joint_limits,
    finger_qpos_adr,
    panda_spec,
)
from reorient.sim.sampling import (
    PlacedObject,
    footprint_radius,
    lying_pose,
    lying_rotation,
    sample_object,
    sample_scene,
    scene_rng,
)
from reorient.sim.scene import (
    TABLE_Z,
    Scene,
    build_scene,
)
from reorient.sim.scene_file import (
    SceneFileError,
    file_digest,
    load_scene_file,
    parse_scenes,
    scene_to_dict,
    write_scene_file,
)

__all__ = [
    "ARM_JOINTS",
    "CLEARANCE_EVERY",
    "DISTAL_BODIES",
    "FINGER_JOINTS",
    "FINGER_OPEN",
    "HAND_BODIES",
    "HOME_Q",
    "SLIP_JOINTS",
    "TABLE_Z",
    "TCP_OFFSET",
    "PlacedObject",
    "Scene",
    "SceneFileError",
    "add_slippage_joints",
    "arm_joint_limits",
    "body_collision_geoms",
    "build_scene",
    "file_digest",
    "finger_qpos_adr",
    "footprint_radius",
    "geom_lowest_z",
    "hand_lowest_z",
    "load_scene_file",
    "lying_pose",
    "lying_rotation",
    "panda_spec",
    "parse_scenes",
    "robot_lowest_points",
    "sample_object",
    "sample_scene",
    "scene_rng",
    "scene_to_dict",
    "write_scene_file",
]
