"""MuJoCo iCub simulator bridge.

Pure-Python core (no ROS): `sim_bridge.model` (MjSpec builder + compiled-model cache),
`sim_bridge.sim` (IcubSim: reset, commands, sensors, pushes, fall detection),
`sim_bridge.mapping` (MuJoCo <-> pinocchio joint order, qpos/qvel conversions),
`sim_bridge.render` (offscreen MP4/PNG). The ROS node (`sim_bridge.node`) wraps IcubSim.
"""
