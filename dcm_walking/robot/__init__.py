"""dcm_walking.robot"""
