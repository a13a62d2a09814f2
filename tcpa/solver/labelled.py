"""Named dimensions, coordinates and units for arrays of equilibria: what turns an
:class:`~tcpa.solver.result.EquilibriumResult` into an ``xarray.Dataset`` or a tidy ``pandas.DataFrame``,
and the CF attributes of a status array (``flag_values``, ``flag_meanings``).

A dimension of the broadcast inputs is named after the first input that varies along it
(``temperature``, then the load, ``torque``, ``end_rotation``, the rest-helix arrays), and that
input's values along it are the dimension's coordinate when it varies along no other axis.
"""

from __future__ import annotations

import numpy as np

from tcpa.errors import MissingExtraError
from tcpa.solver.status import STATUS_TEXT, Status

#: Units of the per-point quantities of an equilibrium result.
UNITS = {
    "alpha": "rad",
    "l": "m",
    "tau_i": "rad/m",
    "torque": "N m",
    "force": "N",
    "strain": "-",
    "temperature": "C",
    "residual": "-",
    "iterations": "",
    "stable": "",
    "min_eigenvalue": "-",
    "status": "",
    "end_rotation": "rad",
    "alpha_0": "rad",
    "l_0": "m",
    "tau_00": "rad/m",
}
#: The per-point variables of a result, in the order they are listed.
VARIABLES = (
    "alpha",
    "l",
    "tau_i",
    "strain",
    "force",
    "torque",
    "temperature",
    "residual",
    "iterations",
    "stable",
    "min_eigenvalue",
    "status",
)


def status_flags() -> dict:
    """CF attributes of a status array: the codes and their names (space-separated)."""
    return {
        "flag_values": np.array([int(s) for s in Status], dtype=np.int8),
        "flag_meanings": " ".join(s.name.lower() for s in Status),
        "long_name": "outcome of the equilibrium solve",
        "codes": "; ".join(f"{int(s)}: {STATUS_TEXT[s]}" for s in Status),
    }


def name_dimensions(named: dict, shape: tuple) -> tuple[tuple[str, ...], dict[str, np.ndarray]]:
    """(dimension names, coordinates) of inputs ``named`` (name -> array or None) broadcast to
    ``shape`` (see the module)."""
    dims, coords = [], {}
    arrays = {k: np.asarray(v, dtype=float) for k, v in named.items() if v is not None}
    nd = len(shape)
    for axis in range(nd):
        name = None
        for k, a in arrays.items():
            a_shape = (1,) * (nd - a.ndim) + a.shape
            if a_shape[axis] > 1 and k not in dims:
                name = k
                if sum(n > 1 for n in a_shape) == 1:
                    coords[k] = a.reshape(-1)
                break
        dims.append(name or f"axis_{axis}")
    return tuple(dims), coords


def to_xarray(res):
    """The result as an ``xarray.Dataset``: named dimensions, coordinates, units as attributes and
    the status as CF flags (needs the extra ``tcpa[xarray]``)."""
    try:
        import xarray as xr
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise MissingExtraError("to_xarray needs xarray: pip install 'tcpa[xarray]'") from exc
    dims = res.dims or tuple(f"axis_{i}" for i in range(np.ndim(res.status)))
    data = {}
    for k in VARIABLES:
        if k in res.coords:
            continue
        attrs = {"units": UNITS[k]}
        if k == "status":
            attrs.update({a: v for a, v in status_flags().items() if a != "codes"})
        data[k] = (dims, np.asarray(getattr(res, k)), attrs)
    coords = {k: (k, np.asarray(v), {"units": UNITS.get(k, "")}) for k, v in res.coords.items()}
    return xr.Dataset(data, coords=coords, attrs={"tol": res.tol, "fiber_area_m2": res.fiber_area})


def to_dataframe(res):
    """The result as a tidy ``pandas.DataFrame``: one row per point, a column per dimension (its
    coordinate, or the index along it) and per variable, the status also as its name."""
    import pandas as pd

    shape = np.shape(res.status)
    dims = res.dims or tuple(f"axis_{i}" for i in range(len(shape)))
    idx = np.indices(shape).reshape(len(shape), -1) if shape else np.zeros((0, 1), dtype=int)
    cols = {}
    for d, ix in zip(dims, idx, strict=True):
        cols[d] = res.coords[d][ix] if d in res.coords else ix
    for k in VARIABLES:
        if k not in res.coords:
            cols[k] = np.broadcast_to(np.asarray(getattr(res, k)), shape).reshape(-1)
    cols["status_name"] = [Status(int(s)).name.lower() for s in cols["status"]]
    return pd.DataFrame(cols)
