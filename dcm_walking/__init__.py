"""dcm_walking: DCM-based walking architectures (Romualdi et al., Humanoids 2018)."""
__version__ = '0.1.0'
