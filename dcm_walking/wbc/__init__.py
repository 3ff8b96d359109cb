"""dcm_walking.wbc"""
