"""Read-outs of a ``TrainSimulator`` that only the tests need, moved out of the simulator (which keeps
what the package uses); each reads the simulator's live buffers. A uniquely named module, as
physics_helpers, so that any test file can import it."""

from __future__ import annotations

from monorail_env.physics import kernel as K
from monorail_env.physics.simulator import TrainSimulator


def speed_reference_mps(sim: TrainSimulator) -> float:
    """The speed controller's set speed now (m/s): what ``set_speed_reference_mps`` (or ``reset``) wrote
    into the kernel's global parameters."""
    return float(sim.gp[K.GP_VREF])
