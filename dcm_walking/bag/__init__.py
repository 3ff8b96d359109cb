"""dcm_walking.bag"""
