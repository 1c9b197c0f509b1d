"""Small Taichi helpers shared by the kernels that carry an angle by its cosine and sine."""

from railti.kernels import runtime

ti = runtime()


@ti.func
def rotate(c: float, s: float, d: float):
    """(cos, sin) of α + d from those of α: the rotation by d, by its Taylor series for the
    small steps of a Newton iteration (|d| < 1e-3 rad: truncation < 1e-21), else by cos/sin;
    a kernel that walks an angle in small steps then needs no trigonometric calls."""
    cd, sd = 0.0, 0.0
    if ti.abs(d) < 1.0e-3:
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 / 24.0)
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 / 120.0))
    else:
        cd, sd = ti.cos(d), ti.sin(d)
    return c * cd - s * sd, s * cd + c * sd
