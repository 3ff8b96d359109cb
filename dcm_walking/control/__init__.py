"""dcm_walking.control"""
