"""railti.kernels.Relaunch: a captured Taichi launch context relaunched with each call's
arguments."""

import numpy as np


def test_relaunch_scalars_follow_the_kernel_types():
    # Relaunch sets a scalar as the kernel declares it (an int passed for an f64 parameter
    # must still reach it as a float on later launches), and sees an array's new shape after
    # an in-place reshape of the same object; expected values by hand.
    from railti.kernels import Relaunch, runtime

    ti = runtime()

    @ti.kernel
    def fill(out: ti.types.ndarray(dtype=ti.f64, ndim=2), x: ti.f64, n: ti.i32):
        for i, j in ti.ndrange(out.shape[0], out.shape[1]):
            out[i, j] = x * n + i * out.shape[1] + j

    launch = Relaunch(fill)
    out = np.zeros((2, 6))
    for x, n in ((1, 3), (2, 4), (0.5, 5)):
        launch(out, x, n)
        np.testing.assert_array_equal(out, x * n + np.arange(12.0).reshape(2, 6))
    assert launch.bound
    out.shape = (3, 4)
    launch(out, 1.0, 1)
    np.testing.assert_array_equal(out, 1.0 + np.arange(12.0).reshape(3, 4))
