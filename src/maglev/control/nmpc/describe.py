"""What defines a built controller, as JSON-serialisable data for results files."""

from __future__ import annotations

from maglev.control.nmpc.presets import get_preset


def controller_config(controller, weights: str) -> dict:  # noqa: ANN001 - any NmpcController
    """The configuration of ``controller`` (preset, grid, scaled weights, bounds, solver options).

    Parameters
    ----------
    controller : NmpcController
        A built controller (``spec``, ``name``, ``U_nom``).
    weights : str
        Name of the weight preset it was built with (recorded as given).

    Returns
    -------
    dict
        JSON-serialisable.
    """
    spec = controller.spec
    preset = get_preset(controller.name)
    return {
        "name": controller.name, "model": preset.model, "horizon": preset.horizon,
        "intervals": preset.intervals, "weights": weights, "W_scaled": [float(w) for w in spec.W],
        "u_bounds": list(spec.u_bounds), "nlp_tol": spec.nlp_tol, "max_sqp_iter": spec.max_sqp_iter,
        "qp_solver_cond_N": spec.qp_solver_cond_N, "U_nom": controller.U_nom,
        "I_nom": spec.model.I_nom, "solver_options": {k: str(v) for k, v in spec.solver_options.items()},
        "body_reference": getattr(controller, "body_reference", "guideway"),
        "gap_reference": getattr(controller, "gap_reference", "guideway"),
    }
