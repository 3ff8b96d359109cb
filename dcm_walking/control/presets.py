"""The control configs of the params YAML, ready-made for tests and benchmarks.

Read from params/dcm_walking.yaml then params/variants/<variant>.yaml (section `dcm_controller`),
through the same mapping as the dcm_controller node (control/config.pipeline_config), so a
preset is exactly the config a walk with these files runs: nothing is written twice. Each
function takes keyword overrides of the config's fields (dataclasses.replace, validated again).
The variant is named explicitly where it matters; DEFAULT_VARIANT is walk.py's default
architecture (instantaneous DCM law, position-controlled robot).
"""
from __future__ import annotations

import dataclasses
import functools
import os


from dcm_walking.control.config import pipeline_config
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousConfig
from dcm_walking.control.dcm_mpc import DcmMpcConfig
from dcm_walking.control.pipeline import PipelineConfig
from dcm_walking.control.zmp_com import ZmpComConfig
from dcm_walking.errors import ConfigError
from dcm_walking.estimation.state_estimator import StateEstimatorConfig
from dcm_walking.paths import params_dir

NODE = 'dcm_controller'
VARIANTS = ('instantaneous_position', 'instantaneous_velocity', 'predictive_position',
            'predictive_velocity')
DEFAULT_VARIANT = 'instantaneous_position'


class YamlSection:
    """One node's parameters from params files (later files override earlier ones), with the
    typed getters of control/config.py's reader. Missing key or wrong type: ConfigError naming
    the files and the key (no defaults; an int is not a float, as in rcl)."""

    def __init__(self, node: str, files: list):
        from dcm_walking.ros._params import RosArgs   # the files as rcl applies them (no middleware)
        self.node, self.files = node, list(files)
        self.values = {k: v for k, (v, _src) in RosArgs(params_files=self.files).values_for(node).items()}

    def _get(self, name, types, what):
        if name not in self.values:
            raise ConfigError('%s: node %s: parameter %s is not set'
                              % (', '.join(self.files), self.node, name))
        v = self.values[name]
        if type(v) not in types:
            raise ConfigError('%s: node %s: parameter %s = %r, expected %s'
                              % (', '.join(self.files), self.node, name, v, what))
        return v

    def float(self, name) -> float:
        return self._get(name, (float,), 'a double')

    def int(self, name) -> int:
        return self._get(name, (int,), 'an integer')

    def bool(self, name) -> bool:
        return self._get(name, (bool,), 'a bool')

    def str(self, name) -> str:
        return self._get(name, (str,), 'a string')

    def floats(self, name) -> list:
        v = self._get(name, (list,), 'a list of doubles')
        if not all(type(x) is float for x in v):
            raise ConfigError('%s: node %s: parameter %s = %r, expected a list of doubles'
                              % (', '.join(self.files), self.node, name, v))
        return list(v)

    def choice(self, name, options) -> str:
        v = self.str(name)
        if v not in options:
            raise ConfigError('%s: node %s: parameter %s = %r, expected one of %s'
                              % (', '.join(self.files), self.node, name, v, ', '.join(options)))
        return v


def params_files(variant: str) -> list:
    """The files walk.py applies for this variant, in order."""
    if variant not in VARIANTS:
        raise ConfigError('preset variant %r is not one of %s' % (variant, ', '.join(VARIANTS)))
    d = params_dir()
    return [os.path.join(d, 'dcm_walking.yaml'), os.path.join(d, 'variants', variant + '.yaml')]


@functools.lru_cache(maxsize=None)
def _pipeline(variant: str) -> PipelineConfig:
    P = YamlSection(NODE, params_files(variant))
    try:
        return pipeline_config(P, lockstep=P.bool('lockstep'))
    except ValueError as e:
        raise ConfigError('%s: node %s: %s' % (', '.join(P.files), NODE, e)) from e


def pipeline(variant: str = DEFAULT_VARIANT, **overrides) -> PipelineConfig:
    return dataclasses.replace(_pipeline(variant), **overrides)


def instantaneous(**overrides) -> DcmInstantaneousConfig:
    return dataclasses.replace(_pipeline(DEFAULT_VARIANT).instantaneous, **overrides)


def mpc(**overrides) -> DcmMpcConfig:
    return dataclasses.replace(_pipeline(DEFAULT_VARIANT).mpc, **overrides)


def zmp_com(**overrides) -> ZmpComConfig:
    return dataclasses.replace(_pipeline(DEFAULT_VARIANT).zmp_com, **overrides)


def estimator(**overrides) -> StateEstimatorConfig:
    return dataclasses.replace(_pipeline(DEFAULT_VARIANT).estimator, **overrides)


DT = _pipeline(DEFAULT_VARIANT).dt                   #: control period [s] (100 Hz)
COM_HEIGHT = _pipeline(DEFAULT_VARIANT).com_height   #: LIPM height z0 [m]
GRAVITY = _pipeline(DEFAULT_VARIANT).gravity
