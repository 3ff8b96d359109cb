"""dcm_walking.planning"""
