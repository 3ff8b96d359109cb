"""dcm_walking.ros"""
