"""Rerun recording of a corrugation campaign (``railti corrugation --rerun FILE.rrd``), on the
timeline ``update`` (sequence 0 = the initial state):

    rail/roughness        N_irr along the section under the wheel, a line strip of points
                          (x [m], r [µm])
    spectrum/<band>       the band's level [dB re 1 µm] (a scalar series per band, e.g.
                          ``spectrum/2.51cm``)
    patch/<field>/p1      the fields of the last step of the update's last passage in mm, as
                          every command draws a patch (:mod:`railti.io.rerun_patch`: pressure_MPa,
                          traction_MPa, slip_velocity_m_s, state, ...; scales: their ranges);
                          a vehicle passage's followed wheel: each of its patches (p1, p2: NORM +
                          TANG on an exact wheelset, Hertz + FASTSIM on the table's)
    traffic/tonnage       the traffic run so far [MGT] (a scalar series)

Rerun (0.41, pinned) is imported here: import this module only when a recording is asked for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from railti.errors import InputError
from railti.io.rerun_patch import PatchLogger, patch_views
from railti.model.contact.patch_fields import THEORY_LABELS, PatchFields


class CorrugationRecording:
    """A new recording at ``path`` with a view per patch of ``slots``; :meth:`add` logs one update."""

    def __init__(self, path: str | Path, x: np.ndarray, bands: np.ndarray, slots: tuple[str, ...] = ("p1",)):
        self.x = np.asarray(x, float)
        self.names = [f"spectrum/{100 * b:.2f}cm" for b in bands]
        self.rec = rr.RecordingStream("railti")
        blueprint = rrb.Blueprint(rrb.Vertical(
            rrb.Spatial2DView(name="roughness along the rail (x [m], µm)", origin="rail"),
            rrb.TimeSeriesView(name="band levels [dB re 1 µm]", origin="spectrum"),
            rrb.Horizontal(*patch_views("patch", list(slots), fields=("pressure", "traction", "slip", "state")))))
        try:
            self.rec.save(str(path), default_blueprint=blueprint)
        except Exception as exc:  # rerun raises its own error types for unwritable paths
            raise InputError(f"{path}: cannot write Rerun recording ({exc})") from None
        self.patches = PatchLogger(self.rec)

    def add(self, update: int, line: np.ndarray, levels: np.ndarray, contact=None,
            tonnage: float | None = None) -> None:
        """Update ``update``: the roughness under the wheel (nx,) [m], the band levels (nb,)
        [dB], if given the last ContactResult of its passages (a vehicle passage: the followed
        wheel's PatchFields, a list) and the traffic so far [MGT]."""
        rec = self.rec
        rec.set_time("update", sequence=int(update))
        if tonnage is not None:
            rec.log("traffic/tonnage", rr.Scalars(float(tonnage)))
        rec.log("rail/roughness", rr.LineStrips2D([np.column_stack([self.x, 1e6 * np.asarray(line)])]))
        for name, level in zip(self.names, levels):
            rec.log(name, rr.Scalars(float(level)))
        if isinstance(contact, list):                    # a vehicle passage's PatchFields
            for patch in contact:
                self.patches.log("patch", patch)
        elif contact is not None and contact.pressure is not None and contact.grid is not None:
            self.patches.log("patch", PatchFields.of_result("p1", THEORY_LABELS.get(contact.method, contact.method),
                                                            contact))

    def close(self) -> None:
        self.patches.finish()
        self.rec.flush()
        self.rec.disconnect()
