"""The cueing algorithm a washout reference names (``WashoutReference.cueing``).

``classical``: the washout diagram (:func:`stewart_fapc.cueing.workspace.response`);
``mpc``: the model-predictive cueing (:func:`stewart_fapc.cueing.mpc.run_mpc`), whose
workspace box is first checked against the stroke limits
(:func:`stewart_fapc.cueing.mpc_model.check_box`). Both return an object with ``times``
(N,) s and ``pose_offset`` (N, 6) m, rad.
"""

from __future__ import annotations

from stewart_fapc.config import schema
from stewart_fapc.cueing import mpc, mpc_model, workspace
from stewart_fapc.cueing.vehicle import VehicleMotion


def cueing_response(reference: schema.WashoutReference, vehicle: VehicleMotion, duration: float,
                    geometry: schema.Geometry):
    """The pose offsets of ``reference``'s cueing on ``vehicle`` over ``duration`` s."""
    if reference.cueing == "mpc":
        if reference.mpc.stroke_constraint == "box":
            mpc_model.check_box(reference.mpc.workspace_box, geometry)
        return mpc.run_mpc(reference, vehicle, duration, geometry=geometry)
    if reference.cueing == "classical":
        return workspace.response(reference, vehicle, duration)
    raise ValueError(f"reference.cueing: unknown value {reference.cueing!r}; choose one of "
                     f"{list(schema.CUEING_ALGORITHMS)}")
