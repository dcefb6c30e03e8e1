"""three.js JSON for the few shapes the arm is made of, with repeatable uuids.

meshcat's viewer loads objects with three.js' ``ObjectLoader``: a dict with the
object, its geometry and its material, each named by a uuid. meshcat-python
draws those uuids at random (uuid1), so two runs never give the same bytes.
Here every uuid is a uuid5 of the object's scene path, so the same scene gives
the same commands and the same static HTML every time.

Lengths are whatever the scene uses (inches for the arm); colours are
0xRRGGBB integers. three.js cylinders stand along their y axis.

>>> obj = mesh("/teachmover/arm/base/box", box([1, 2, 3]), phong(0x222222))
>>> obj["object"]["type"], obj["geometries"][0]["type"], obj["materials"][0]["color"]
('Mesh', 'BoxGeometry', 2236962)
>>> obj["object"]["uuid"] == mesh("/teachmover/arm/base/box", box([1, 2, 3]), phong(0))[
...     "object"]["uuid"]
True
"""

from __future__ import annotations

import uuid

import numpy as np

from .commands import float32_array

__all__ = [
    "uuid_for",
    "box",
    "cylinder",
    "sphere",
    "segments",
    "phong",
    "line_material",
    "mesh",
]

# A fixed namespace for tmlib's scene uuids (uuid5 of the project's name).
_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "tmlib.viz")


def uuid_for(path: str, role: str) -> str:
    """A uuid that depends only on the scene path and the role (object, geometry...).

    >>> uuid_for("/teachmover/arm/hand", "geometry")
    '54f0f09e-5a76-58fb-b687-f187dc84eda7'
    >>> uuid_for("/a", "object") == uuid_for("/a", "object") != uuid_for("/a", "geometry")
    True
    """
    return str(uuid.uuid5(_NAMESPACE, f"{path}#{role}"))


def _positive(values, what):
    a = np.asarray(values, dtype=float)
    if not np.isfinite(a).all() or (a <= 0).any():
        raise ValueError(f"{what} must be positive numbers, got {values!r}")
    return [float(v) for v in a.ravel()]


def box(size) -> dict:
    """A box ``[x, y, z]`` long, centred on its origin.

    >>> box([1, 2, 3])
    {'type': 'BoxGeometry', 'width': 1.0, 'height': 2.0, 'depth': 3.0}
    """
    w, h, d = _positive(size, "a box's size [x, y, z]")
    return {"type": "BoxGeometry", "width": w, "height": h, "depth": d}


def cylinder(height, radius, radius_top=None, segments=32) -> dict:
    """A cylinder (or a cone, with ``radius_top``) along y, centred on its origin.

    >>> cylinder(2, 0.5)["radiusTop"]
    0.5
    """
    height, radius = _positive([height, radius], "a cylinder's height and radius")
    top = radius if radius_top is None else float(radius_top)
    if not top >= 0:
        raise ValueError(f"radius_top must be >= 0, got {radius_top!r}")
    return {
        "type": "CylinderGeometry",
        "radiusTop": top,
        "radiusBottom": radius,
        "height": height,
        "radialSegments": int(segments),
    }


def sphere(radius, segments=24) -> dict:
    """A sphere centred on its origin.

    >>> sphere(1)["type"]
    'SphereGeometry'
    """
    (radius,) = _positive([radius], "a sphere's radius")
    return {
        "type": "SphereGeometry",
        "radius": radius,
        "widthSegments": int(segments),
        "heightSegments": int(segments) // 2,
    }


def segments(points, colors=None) -> dict:
    """Line segments: each pair of rows of ``points`` (N, 3) is one segment.

    ``colors`` (N, 3), 0-1, colours each point (use a material with
    ``vertex_colors=True``).

    >>> segments([[0, 0, 0], [1, 0, 0]])["data"]["attributes"]["position"]["itemSize"]
    3
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) % 2 or not np.isfinite(p).all():
        raise ValueError(f"segments need finite (2k, 3) points, got shape {p.shape}")
    attributes = {"position": _attribute(p)}
    if colors is not None:
        c = np.asarray(colors, dtype=float)
        if c.shape != p.shape:
            raise ValueError(f"colors must have the points' shape {p.shape}, got {c.shape}")
        attributes["color"] = _attribute(c)
    return {"type": "BufferGeometry", "data": {"attributes": attributes}}


def _attribute(values):
    return {
        "itemSize": 3,
        "type": "Float32Array",
        "array": float32_array(values),
        "normalized": False,
    }


def phong(color, opacity=1.0, shininess=30.0) -> dict:
    """A shiny (Phong) material.

    >>> phong(0xff0000, opacity=0.5)["transparent"]
    True
    """
    return {
        "type": "MeshPhongMaterial",
        "color": _color(color),
        "shininess": float(shininess),
        "side": 2,  # both sides: thin boxes and open cones look right from below
        "transparent": bool(opacity < 1),
        "opacity": float(opacity),
    }


def line_material(color, vertex_colors=False) -> dict:
    """A material for lines (always one pixel wide in WebGL).

    >>> line_material(0x000080)["type"]
    'LineBasicMaterial'
    """
    return {
        "type": "LineBasicMaterial",
        "color": _color(color),
        "vertexColors": bool(vertex_colors),
    }


def _color(color):
    if not isinstance(color, int | np.integer) or not 0 <= color <= 0xFFFFFF:
        raise ValueError(f"a colour is an integer 0xRRGGBB, got {color!r}")
    return int(color)


def mesh(path: str, geometry: dict, material: dict, matrix=None, kind: str = "Mesh") -> dict:
    """The object JSON of ``set_object`` for one shape, with uuids from ``path``.

    ``matrix`` (4x4) places the shape in its node's frame; ``kind`` is
    ``"Mesh"`` for solids and ``"LineSegments"`` for lines.

    >>> o = mesh("/a", sphere(1), phong(0xffffff), matrix=np.diag([1.0, 1, 1, 1]))
    >>> o["object"]["matrix"][:5]
    [1.0, 0.0, 0.0, 0.0, 0.0]
    """
    if kind not in ("Mesh", "LineSegments", "Line"):
        raise ValueError(f"kind must be 'Mesh', 'LineSegments' or 'Line', not {kind!r}")
    m = np.eye(4) if matrix is None else np.asarray(matrix, dtype=float)
    if m.shape != (4, 4):
        raise ValueError(f"matrix must be 4x4, got shape {m.shape}")
    geometry = {"uuid": uuid_for(path, "geometry"), **geometry}
    material = {"uuid": uuid_for(path, "material"), **material}
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [geometry],
        "materials": [material],
        "object": {
            "uuid": uuid_for(path, "object"),
            "type": kind,
            "geometry": geometry["uuid"],
            "material": material["uuid"],
            "matrix": m.T.ravel().tolist(),
        },
    }
