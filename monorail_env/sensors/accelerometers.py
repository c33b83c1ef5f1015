"""Car-body accelerometers and gyroscopes, as a real vehicle's floor sensors would read them.

Linear channels are the specific force in the car-body frame with the static 1 g removed from the
vertical channel (so a body at rest on a level beam reads zero, and a canted body in a curve reads
the unbalanced lateral acceleration a passenger feels). Angular channels are the body-frame
angular accelerations. Computed after ``mj_step`` from ``qacc`` (the acceleration of that step) by
``physics.kernel.body_accelerations``, the kernel's formula for its ride sensors
(``floor_point_acceleration``): the physics layer reads the points and names here, so this module
imports nothing from it.
"""

from __future__ import annotations

import numpy as np

from ..names import ANGULAR_AXES, DIRECTIONS, FLOOR_POINTS
from ..vehicle.layout import GRAVITY_MPS2

#: Measuring points per car, in this order (names used in recorded columns: ``names.FLOOR_POINTS``).
POINTS = FLOOR_POINTS
#: (DIRECTIONS, re-exported: the linear channels in the car-body frame, x, y, z.)
#: Angular channels: about x, y, z (``names.ANGULAR_AXES``).
ANGULAR = ANGULAR_AXES


def floor_points(layout) -> np.ndarray:
    """(n_cars, 3, 3) floor points above the front bogie, at the centre and above the rear bogie, from
    the car body's CoM (of a flexible body: from the car's centre, both halves' origin; the rear point
    is on the rear half, the others on the front half: ``physics.assembly.KernelTables.floor_point_i``)."""
    cb = layout.vehicle.car_body
    pts = np.zeros((layout.n_cars, len(POINTS), 3))
    for c, car in enumerate(layout.cars):
        dz = car.floor_z_m - car.body_z_m
        half = cb.bogie_centre_distance_m / 2 - cb.accelerometer_inboard_m
        pts[c] = [(half, 0.0, dz), (0.0, 0.0, dz), (-half, 0.0, dz)]
    return pts


__all__ = ["ANGULAR", "DIRECTIONS", "GRAVITY_MPS2", "POINTS", "floor_points"]
