"""Seat results a reader can interpret (see the docs: model/seat_results).

- Body points by name (``neck``, ``hip``, ``knee``, ``foot``, ``torso_com`` …) with the letters of
  the paper's figures kept in a ``point_label`` coordinate.
- Body angles in degrees (``segment_angle``, units ``"deg"``); the coordinate vector ``q`` keeps the
  model's SI units (m and rad), stated per coordinate in ``coordinate_units``.
- Linear modes as point displacements (m), scaled so the point that moves most moves
  ``MODE_SCALE``, with body rotations in degrees and a label naming the dominant motion
  (``mode_motions``).

Everything reads the coordinates, points and bodies from the model instance, so a head or a
pivoting seat back appears without code here.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..io import variable
from ._model import SeatOccupant

# Letters of the paper's figures (and of SeatOccupant.point_names) -> the names results use.
POINT_NAMES = {
    "A": "neck",
    "B": "hip",
    "C": "knee",
    "D": "foot",
    "G1": "torso_com",
    "G2": "femur_com",
    "G3": "shin_com",
    "E": "head_top",
    "G4": "head_com",
}
# Angle coordinates (q[2:]) -> the rigid body they turn.
SEGMENT_OF = {
    "theta1": "torso",
    "theta2": "femur",
    "theta3": "shin",
    "theta_head": "head",
    "theta_back": "seat_back",
}
MODE_SCALE = 0.01  # m: a mode shape's largest point displacement
MOTIONS = ("vertical", "fore-aft", "pitch", "knee/leg", "head", "seat back")


def point_names(model: SeatOccupant) -> list[str]:
    return [POINT_NAMES.get(p, p) for p in model.point_names]


def point_coords(model: SeatOccupant, dim: str = "point", letters: tuple[str, ...] | None = None) -> dict:
    """The ``dim`` coordinate (point names) and ``<dim>_label`` (the paper's letters)."""
    letters = tuple(model.point_names) if letters is None else letters
    names = [POINT_NAMES.get(p, p) for p in letters]
    return {
        dim: xr.Variable(dim, names, {"long_name": "body point (seat frame: x forward, z up)"}),
        f"{dim}_label": xr.Variable(dim, list(letters), {"long_name": "letter in the paper's figures"}),
    }


def segments(model: SeatOccupant) -> list[str]:
    """The rigid bodies whose angles are q[2:], in that order."""
    return [SEGMENT_OF.get(c, c) for c in model.coordinates[2:]]


def coordinate_coords(model: SeatOccupant) -> dict:
    """The ``coordinate`` coordinate with its units (attrs and a ``coordinate_units`` coordinate)."""
    units = list(model.coordinate_units)
    return {
        "coordinate": xr.Variable(
            "coordinate",
            list(model.coordinates),
            {"units": ", ".join(units), "long_name": "hip (xi, zeta) in the seat frame, body angles from +x"},
        ),
        "coordinate_units": xr.Variable("coordinate", units),
    }


def segment_coords(model: SeatOccupant) -> dict:
    return {"segment": xr.Variable("segment", segments(model), {"long_name": "rigid body"})}


def q_units(model: SeatOccupant) -> str:
    return ", ".join(model.coordinate_units)


def segment_angles_deg(q: np.ndarray) -> np.ndarray:
    """Body angles (deg, from +x) of coordinate vectors ``q`` (..., n_q)."""
    return np.rad2deg(np.asarray(q)[..., 2:])


def _point_jacobian(model: SeatOccupant, q) -> np.ndarray:
    return np.asarray(_points_jacfwd(model, jnp.asarray(q)))  # (n_point, 2, n_q)


@eqx.filter_jit
def _points_jacfwd(model: SeatOccupant, q):  # one compile instead of ~20 op by op
    return jax.jacfwd(model.points)(q)


def mode_point_shapes(model: SeatOccupant, q, shapes) -> tuple[np.ndarray, np.ndarray]:
    """Mode shapes (n_q × n_mode, in q) as point displacements (n_mode, n_point, 2) in m and the
    matching q shapes (n_q, n_mode), both scaled so the point that moves most moves MODE_SCALE
    and signed so the largest point displacement component is positive (NaN shapes stay NaN).
    A pivoting seat back counts its centre of mass among the points that move."""
    shapes = np.asarray(shapes, dtype=float)
    d = np.einsum("pan,nm->mpa", _point_jacobian(model, q), shapes)
    back = _back_motion(model, shapes)
    out_d, out_q = np.full_like(d, np.nan), np.full_like(shapes, np.nan)
    for m in range(shapes.shape[1]):
        if not np.all(np.isfinite(d[m])):
            continue
        big = max(np.max(np.linalg.norm(d[m], axis=-1)), np.nan_to_num(back[m]))
        if big == 0:
            continue
        flat = d[m].ravel()
        if not np.any(flat):  # only the seat back moves: sign it by its angle
            flat = shapes[:, m]
        s = MODE_SCALE / big * np.sign(flat[np.argmax(np.abs(flat))])
        out_d[m], out_q[:, m] = d[m] * s, shapes[:, m] * s
    return out_d, out_q


def _back_motion(model: SeatOccupant, q_shapes: np.ndarray) -> np.ndarray:
    """Displacement (m) of a pivoting back's centre of mass per mode (NaN without a pivot)."""
    if not model.has_back_pivot:
        return np.full(q_shapes.shape[1], np.nan)
    r = float(np.asarray(model.seat.back_pivot.com_distance).reshape(-1)[0])
    return np.abs(q_shapes[model.back_index]) * r


def mode_motions(model: SeatOccupant, disp: np.ndarray, q_shapes: np.ndarray) -> np.ndarray:
    """How far each candidate motion moves a body point in each mode (n_mode, len(MOTIONS)), m.

    - vertical / fore-aft: the hip's own vertical / fore-aft displacement;
    - pitch: the torso turning about the hip, seen at the neck (|Δneck − Δhip|);
    - knee/leg: the thigh turning about the hip, seen at the knee (|Δknee − Δhip|); the foot is not
      scored, as it only slides along the floor pan where the legs put it;
    - head: the head turning about the neck, seen at the top of the head (with a head);
    - seat back: the pivoting back's centre of mass (|Δθ_back| · com_distance, with a pivot).

    The label of a mode is the motion with the largest score (``mode_labels``).
    """
    names = point_names(model)
    at = {n: disp[:, names.index(n)] for n in ("neck", "hip", "knee")}
    nan = np.full(disp.shape[0], np.nan)
    head = nan
    if "head_top" in names:
        head = np.linalg.norm(disp[:, names.index("head_top")] - at["neck"], axis=-1)
    return np.stack(
        [
            np.abs(at["hip"][:, 1]),
            np.abs(at["hip"][:, 0]),
            np.linalg.norm(at["neck"] - at["hip"], axis=-1),
            np.linalg.norm(at["knee"] - at["hip"], axis=-1),
            head,
            _back_motion(model, q_shapes),
        ],
        axis=-1,
    )


def mode_labels(scores: np.ndarray) -> np.ndarray:
    """The dominant motion of each mode (the largest of ``mode_motions``), '' for NaN modes."""
    scores = np.asarray(scores)
    ok = np.isfinite(scores).any(axis=-1)
    idx = np.argmax(np.where(np.isfinite(scores), scores, -np.inf), axis=-1)
    return np.where(ok, np.asarray(MOTIONS, dtype=object)[idx], "").astype(str)


def motion_coords() -> dict:
    return {"motion": xr.Variable("motion", list(MOTIONS), {"long_name": "candidate dominant motion"})}


def element_end_points(model: SeatOccupant, q) -> np.ndarray:
    """Skin-side and support-side end points of the foam elements at ``q``: (n_element, 4) as
    (body x, body z, base x, base z) in m, bottom elements first (the posture figure draws them)."""
    q = jnp.asarray(q)
    body = model.body_points(q)
    n_back = jnp.stack([jnp.sin(q[2]), -jnp.cos(q[2])])  # torso normal, forward
    n_bottom = jnp.stack([-jnp.sin(q[3]), jnp.cos(q[3])])  # femur normal, up
    nb = model.seat.n_bottom
    normals = jnp.concatenate([jnp.tile(n_bottom, (nb, 1)), jnp.tile(n_back, (body.shape[0] - nb, 1))])
    base = body - model.element_lengths(q)[:, None] * normals
    return np.asarray(jnp.concatenate([body, base], axis=1))


def element_coords(n_bottom: int, n_back: int) -> dict:
    labels = [f"bottom{i}" for i in range(1, n_bottom + 1)] + [f"back{i}" for i in range(1, n_back + 1)]
    return {"element": xr.Variable("element", labels)}


def posture_variables(g: tuple[str, ...], q: np.ndarray, stack, ends: np.ndarray) -> dict:
    """The equilibrium's readable posture variables (see the docs: model/seat_results): body
    angles in degrees, the H-point, the hip's distances to the support lines, the foot on the
    floor pan and the foam elements' end points. ``stack(fn, shape)`` gathers a report field over
    the grid ``g``; ``q`` (grid…, n_q) and ``ends`` (grid…, n_element, 4) are gathered already."""
    ends_doc = "end point of each foam element, seat frame: "
    out = {
        "segment_angle": variable(
            (*g, "segment"), segment_angles_deg(q), "deg", "body angles from +x (seat frame), q[2:] in deg"
        ),
        "h_point_x": variable(
            g, q[..., 0], "m", "H-point (hip joint B) forward of the seat corner O, seat frame (= q xi)"
        ),
        "h_point_z": variable(
            g, q[..., 1], "m", "H-point height: hip joint B above the seat corner O, seat frame (= q zeta)"
        ),
        "hip_distance_to_pan": variable(
            g,
            stack(lambda r: r.hip_above_pan, ()),
            "m",
            "perpendicular distance of the hip joint B from the seat-pan line (tilted; not h_point_z)",
        ),
        "hip_distance_to_back": variable(
            g,
            stack(lambda r: r.hip_in_front_of_back, ()),
            "m",
            "perpendicular distance of the hip joint B in front of the seat-back line",
        ),
        "foot_above_floor": variable(
            g,
            stack(lambda r: r.foot_floor[1], ()),
            "m",
            "y_f: foot point D above the floor level (floor_depth below O); the foot rests on the "
            "toe board rising forward of the floor corner, so y_f > 0",
        ),
        "foot_from_floor_corner": variable(
            g,
            stack(lambda r: r.foot_floor[0], ()),
            "m",
            "x_f: foot point D forward of the floor/toe-board corner (negative: behind it)",
        ),
    }
    sides = [
        ("body", "x", "skin"),
        ("body", "z", "skin"),
        ("base", "x", "support line"),
        ("base", "z", "support line"),
    ]
    for k, (side, ax, where) in enumerate(sides):
        out[f"element_{side}_{ax}"] = variable(
            (*g, "element"), ends[..., k], "m", ends_doc + f"{ax} on the {where}"
        )
    return out
