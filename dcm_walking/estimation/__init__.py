"""dcm_walking.estimation"""
