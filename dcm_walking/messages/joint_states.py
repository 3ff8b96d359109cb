"""Message conversions shared by several nodes (the per-node ones sit beside each node)."""
from __future__ import annotations

from typing import Tuple, Union

import numpy as np

from dcm_walking import validation


class JointStateReader:
    """A /joint_states message's (name, position, velocity) -> (s, sdot) in the model's joint
    order, or the reason it is refused: sizes differ, non-finite values, unknown names, a joint
    count that is not the model's. The name order is checked once per new order."""

    def __init__(self, robot):
        self.robot = robot
        self._order = None
        self._idx = None

    def read(self, names, position, velocity) -> Union[Tuple[np.ndarray, np.ndarray], str]:
        n = len(names)
        reason = validation.first(
            validation.length(position, n, '/joint_states', 'position'),
            validation.length(velocity, n, '/joint_states', 'velocity'),
            validation.finite(position, '/joint_states', 'position'),
            validation.finite(velocity, '/joint_states', 'velocity'))
        if reason is None and list(names) != self._order:
            reason = validation.known_names(names, self.robot.joint_names, '/joint_states')
            if reason is None and n != self.robot.nj:
                reason = ('/joint_states: %d joints, the model has %d; message dropped'
                          % (n, self.robot.nj))
            if reason is None:
                self._order = list(names)
                self._idx = self.robot.joint_indices(self._order)
        if reason is not None:
            return reason
        s = np.empty(self.robot.nj)
        s[self._idx] = position
        sd = np.empty(self.robot.nj)
        sd[self._idx] = velocity
        return s, sd
