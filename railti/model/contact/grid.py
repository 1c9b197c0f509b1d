"""A uniform potential-contact grid (CONTACT's rectangular potential contact area).

Element (i, j) is the rectangle of size dx × dy centred at x_i = x0 + (i + ½)·dx,
y_j = y0 + (j + ½)·dy [m]; arrays on the grid have shape (nx, ny) and are indexed [i, j] = [x, y]
(DESIGN.md §3). CONTACT's Hertzian grids are MX × MY elements over ±SCALE·a, ±SCALE·b.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railti.errors import InputError


@dataclass(frozen=True)
class Grid:
    """nx × ny elements of dx × dy [m]; (x0, y0) is the corner of element (0, 0) [m]."""

    x0: float
    y0: float
    dx: float
    dy: float
    nx: int
    ny: int

    def __post_init__(self):
        for name in ("nx", "ny"):
            n = getattr(self, name)
            if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
                raise InputError(f"grid: {name} must be a positive integer, got {n!r}")
        for name in ("dx", "dy"):
            d = getattr(self, name)
            if not (isinstance(d, (int, float)) and math.isfinite(d) and d > 0):
                raise InputError(f"grid: element size {name} must be > 0 m, got {d!r}")
        for name in ("x0", "y0"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(f"grid: {name} must be finite, got {getattr(self, name)!r}")

    @classmethod
    def centred(cls, half_x: float, half_y: float, nx: int, ny: int) -> "Grid":
        """nx × ny elements covering [−half_x, half_x] × [−half_y, half_y] [m]."""
        if not (half_x > 0 and half_y > 0):
            raise InputError(f"grid: half-widths must be > 0 m, got {half_x!r}, {half_y!r}")
        return cls(-half_x, -half_y, 2.0 * half_x / nx, 2.0 * half_y / ny, nx, ny)

    @classmethod
    def hertzian(cls, a: float, b: float, nx: int, ny: int, scale: float = 1.1) -> "Grid":
        """CONTACT's grid for an ellipse of semi-axes a, b [m]: ±scale·a × ±scale·b, nx × ny."""
        if not scale > 0:
            raise InputError(f"grid: scale must be > 0, got {scale!r}")
        return cls.centred(scale * a, scale * b, nx, ny)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.nx, self.ny)

    @property
    def size(self) -> int:
        return self.nx * self.ny

    @property
    def element_area(self) -> float:
        """dx·dy [m²]."""
        return self.dx * self.dy

    @property
    def x(self) -> np.ndarray:
        """Element centres along x, shape (nx,) [m]."""
        return self.x0 + (np.arange(self.nx) + 0.5) * self.dx

    @property
    def y(self) -> np.ndarray:
        """Element centres along y, shape (ny,) [m]."""
        return self.y0 + (np.arange(self.ny) + 0.5) * self.dy

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Element centres (X, Y), each of shape (nx, ny) [m]."""
        return np.meshgrid(self.x, self.y, indexing="ij")

    def quadratic_gap(self, A: float, B: float) -> np.ndarray:
        """Undeformed distance h = A x² + B y² at the element centres, shape (nx, ny) [m]."""
        X, Y = self.mesh()
        return A * X * X + B * Y * Y

    def box(self, mask: np.ndarray, margin: tuple[int, int] = (1, 1)) -> tuple[slice, slice] | None:
        """(rows, columns) of the bounding box of ``mask`` (nx, ny), widened by ``margin``
        elements each side within the grid; None when the mask is empty."""
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        if rows.size == 0:
            return None
        mi, mj = margin
        return (slice(max(int(rows[0]) - mi, 0), min(int(rows[-1]) + 1 + mi, self.nx)),
                slice(max(int(cols[0]) - mj, 0), min(int(cols[-1]) + 1 + mj, self.ny)))

    def part(self, si: slice, sj: slice) -> "Grid":
        """The sub-grid of rows si and columns sj (unit-step slices), in place."""
        return Grid(self.x0 + si.start * self.dx, self.y0 + sj.start * self.dy, self.dx, self.dy,
                    si.stop - si.start, sj.stop - sj.start)

    def at_origin(self) -> "Grid":
        """The same elements (size and count) with the corner of element (0, 0) at the origin:
        the key of the influence-operator caches, whose kernels do not depend on where the grid
        lies."""
        return Grid(0.0, 0.0, self.dx, self.dy, self.nx, self.ny)

    def check_field(self, name: str, values) -> np.ndarray:
        """``values`` as a finite float64 array of the grid's shape, else an InputError."""
        arr = np.asarray(values, dtype=np.float64)
        if arr.shape != self.shape:
            raise InputError(f"{name}: shape {arr.shape} does not match the grid {self.shape}")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name}: contains NaN or infinite values")
        return np.ascontiguousarray(arr)
