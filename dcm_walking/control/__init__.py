"""dcm_walking.control: simplified-model control layer (paper Sec. III-B), ROS-free.

- lipm.py               LIPM (1)-(3) helpers, exact ZOH step, min-jerk blend
- polygon.py            support polygons: hull, half-spaces (10), centroid, projection
- dcm_instantaneous.py  eq. (7) with anti-windup and optional ZMP saturation
- dcm_mpc.py            eq. (9)-(12) on OSQP, fixed sparsity, in-place updates, eq. (7) fallback
- zmp_com.py            eq. (13), walking/standing gain schedule (min-jerk), StableDcmModel
- pipeline.py           DcmControllerPipeline: estimation + DCM law + ZMP-CoM, one tick
- config.py             params section dcm_controller -> PipelineConfig (node and presets)
- presets.py            the configs of the params YAML, for tests and benchmarks
- synthetic.py          synthetic straight-walk DCM references (eq. (4)-(6)) for tests/benchmarks
"""
