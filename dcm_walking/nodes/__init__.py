"""dcm_walking.nodes"""
