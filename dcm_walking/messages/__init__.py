"""Message-level helpers shared by the nodes; no node and no middleware here (rclpy stays in
dcm_walking/ros/, the maths in the layers' packages).

- `common`: typed parameter reads, stamps, /diagnostics CDR, rate-limited warnings, run_main.
- `joint_states`: the /joint_states reader of dcm_controller and wbc.
- `reference`: the /walking/reference CDR codec and the lockstep TickGate.
- `tf`: /tf as CDR bytes (without tf2_msgs).
- `markers`: /walking/markers from the recorded /walking/measured and /walking/footsteps.

The conversions used by one node only sit beside it (`nodes/*_io.py`, `sim_bridge/bridge_io.py`).
"""
