"""A corrugation campaign: roughness growth on a rail section over many wheel passages.

The section carries the roughness N_irr(x, y) [m] (height, up positive; paper §4.1) on the
cells of its wear map (x along the section, y across the running band). An *update*:

1. the roughness under the wheel, r(x) = the mean of N_irr over the cells within the static
   contact patch's half-width b of the contact line (the widest of the speeds' patches);
2. one passage per speed of the mix (:mod:`.passage`; in this process or as independent
   tasks on an executor, :mod:`.traffic`), their wear maps weighted by the speeds' weights and
   summed in the mix's order: the wear of one passage of the traffic, d(x, y) [m];
3. the roughness increment: d minus its mean along the section (per y: the uniform part only
   lowers the rail and is kept apart as ``uniform_wear``), low-pass filtered along x (below),
   times the section's end taper (so the section keeps joining the smooth rail outside);
4. the passages of the update, n = ⌊bound / max|increment|⌋ within [1, max_passages]: the
   largest change of the roughness per update stays below ``max_depth_increment``;
5. N_irr ← N_irr − n · increment (worn material lowers the surface), and the band levels.

The campaign ends after ``updates`` updates or, with a tonnage, when its passages reach the
tonnage's axle passages (the last update's n cut to reach it exactly).

**The filter.** A zero-phase low-pass along x, in the wavenumber domain: gain 1 for
wavelengths ≥ ``cutoff_wavelength``, a raised cosine to 0 at half of it. It removes what the
discretisation leaves at the scale of the elements and cells (the patch's strips change in
number as N varies; the cells sample the footprint), which scaling by thousands of passages
would otherwise grow into spurious short-wavelength roughness; the cut-off lies below the
shortest band analysed, so no band's growth is filtered. The physical contact filters are not
this filter: the patch's length averaging the wear comes from the wear being deposited over
the patch's footprint (:class:`~railti.model.wear.maps.RailWearMap`), its averaging of the
roughness the force sees from the passage's ``contact_filter`` (:mod:`.passage`).

**Growth rate.** Per band and update: (L_after − L_before) / n · 1000, in dB per 1000
passages (:data:`GROWTH_RATE_UNIT`), L the band level [dB re 1 µm] of r(x) over the section
(:mod:`.spectrum`).

A campaign is a deterministic function of its case and its state after an update: resumed
from the state written after update k (:class:`CampaignState`), it repeats what an
uninterrupted run does from there.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from railti.model.corrugation.passage import PassageContact, PassageSetup, passage_model
from railti.model.corrugation.pinned_pinned import pinned_pinned_frequency
from railti.model.corrugation.roughness import taper
from railti.model.corrugation.spectrum import band_levels
from railti.model.corrugation.traffic import InProcess
from railti.model.wear.maps import RailWearMap

GROWTH_RATE_UNIT = "dB per 1000 passages"
PASSAGES_PER_RATE = 1000.0


@dataclass(frozen=True)
class CorrugationCase:
    """A campaign (SI). ``setup``: the passage (track, wheel, contact, wear law);
    ``speeds`` [m/s] with ``weights`` (the traffic's mix, normalised); ``updates``;
    ``max_depth_increment`` [m] per update; ``max_passages`` per update; map cells
    ``cell_length`` along x [m] (the setup's element size by default) and ``cell_width``
    across [m] over ±``band_half_width`` [m] of the contact line; the rail ``profile``;
    ``initial`` (nx,) [m] the initial roughness along the section's cells (before the end
    taper of ``taper_length`` [m]); ``cutoff_wavelength`` [m] of the filter (0: none);
    ``bands`` the band centres [m] analysed; ``creepages`` (speeds × (ξ, η, φ)) the creepage
    of each speed's passage (None: the setup's for all), ``contacts`` (speeds × PassageContact)
    each speed's static wheel load and curvatures (None: the setup's), ``curving`` the steady curving state
    per speed they came from (:mod:`.curving`; empty on tangent track) and its ``curve``;
    ``target_passages``: the campaign ends when this many passages are done (a tonnage; None:
    after ``updates``, which bounds it too); ``axle_mass`` [kg] the mass of one axle passage
    (the tonnage per passage); ``band`` (y₀, y₁) [m] the map's extent across the profile (None:
    ±``band_half_width`` of the contact line; a vehicle passage: every patch of its followed
    wheel, :func:`~.vehicle_passage.band_of`)."""

    setup: PassageSetup
    speeds: tuple[float, ...]
    weights: tuple[float, ...]
    updates: int
    max_depth_increment: float
    max_passages: int
    cell_length: float
    cell_width: float
    band_half_width: float
    profile: object
    initial: np.ndarray
    taper_length: float
    cutoff_wavelength: float
    bands: np.ndarray
    creepages: tuple | None = None
    contacts: tuple | None = None
    curve: object = None
    curving: tuple = ()
    target_passages: int | None = None
    axle_mass: float = 0.0
    band: tuple[float, float] | None = None

    def creepage_at(self, index: int) -> tuple[float, float, float]:
        """(ξ, η, φ) of the passage at speed ``index``."""
        return self.setup.creepage if self.creepages is None else tuple(self.creepages[index])

    def contact_at(self, index: int) -> PassageContact | None:
        """The static wheel load and curvatures of the passage at speed ``index`` (None: the
        setup's)."""
        return None if self.contacts is None else self.contacts[index]

    def static_contact(self, index: int) -> PassageContact:
        """:meth:`contact_at` with the setup's ([wheel]) in place of None."""
        s = self.setup
        own = self.contact_at(index)
        return own if own is not None else PassageContact(s.wheel.load, s.curvature_A, s.curvature_B)

    def tonnage(self, passages: int) -> float:
        """The traffic of ``passages`` axle passages [Mt] (million gross tonnes, MGT)."""
        return passages * self.axle_mass / 1.0e9

    def new_map(self) -> RailWearMap:
        """The rail's wear map of the section: over :attr:`band` across, or contact_y ±
        band_half_width where it is None."""
        y = self.setup.contact_y
        y0, y1 = (y - self.band_half_width, y + self.band_half_width) if self.band is None else self.band
        return RailWearMap(self.profile, 0.0, self.setup.section_length, self.cell_length, y0, y1, self.cell_width)

    @property
    def weight_fractions(self) -> np.ndarray:
        w = np.asarray(self.weights, float)
        return w / w.sum()


@dataclass
class CampaignState:
    """After ``update`` updates (0: the start): ``roughness`` (nx, ny) [m], ``passages`` done."""

    update: int
    passages: int
    roughness: np.ndarray


@dataclass
class UpdateRecord:
    """What one update adds to the outputs (SI): its index (1 …), ``passages`` n of the update
    and ``total_passages``; ``roughness`` (nx, ny) [m] after it; ``wear`` (nx, ny) [m] the
    raw wear of its n passages (before filtering and removing the mean); ``uniform_wear``
    (ny,) [m] the mean depth along the section it removed; ``levels`` (nb,) [dB re 1 µm]
    after it, ``growth_rate`` (nb,) [dB per 1000 passages]; ``force_rms`` (speeds,) [N] the
    rms of the contact force's fluctuation over the section per speed; ``elapsed`` [s]."""

    update: int
    passages: int
    total_passages: int
    roughness: np.ndarray
    wear: np.ndarray
    uniform_wear: np.ndarray
    levels: np.ndarray
    growth_rate: np.ndarray
    force_rms: np.ndarray
    elapsed: float = 0.0


def lowpass(values: np.ndarray, dx: float, cutoff: float) -> np.ndarray:
    """The zero-phase low-pass of the module docstring along axis 0 of ``values`` (nx, …)
    sampled every dx [m]; ``cutoff`` [m] ≤ 0 returns the values unchanged."""
    if cutoff <= 0:
        return values
    n = values.shape[0]
    k = np.fft.rfftfreq(n, dx)                 # cycles per metre
    k1, k2 = 1.0 / cutoff, 2.0 / cutoff
    gain = np.where(k <= k1, 1.0, np.where(k >= k2, 0.0, 0.5 * (1 + np.cos(np.pi * (k - k1) / (k2 - k1)))))
    shape = (-1,) + (1,) * (values.ndim - 1)
    return np.fft.irfft(np.fft.rfft(values, axis=0) * gain.reshape(shape), n=n, axis=0)


class Campaign:
    """Runs the updates of a :class:`CorrugationCase` (module docstring); ``passages``: who
    runs an update's passages (:mod:`.traffic`; default: :class:`~.traffic.InProcess` on
    :attr:`model`)."""

    def __init__(self, case: CorrugationCase, passages=None):
        self.case = case
        self.model = passage_model(case.setup)
        self.passages = passages if passages is not None else InProcess(case, self.model)
        #: the ContactResult of the last step in contact of the last update's last passage (a
        #: vehicle passage: the followed wheel's patches at its last step, a list of PatchFields)
        self.last_contact = None
        s = case.setup
        #: f_pp [Hz] of the campaign's track (:mod:`.pinned_pinned`)
        self.pinned_pinned_frequency = pinned_pinned_frequency(s.track_params, s.elements_per_bay)
        template = case.new_map()
        self.x = template.x
        self.y = template.y
        self.shape = template.depth.shape
        self.taper = taper(self.shape[0], int(round(case.taper_length / case.cell_length)))
        b0 = max(self.model.hertz_at(case.static_contact(i)).b for i in range(len(case.speeds)))
        near = np.abs(self.y - case.setup.contact_y) <= max(b0, 0.5 * case.cell_width)
        self._running = near / near.sum()

    def start(self) -> CampaignState:
        """The state before the first update: the initial roughness, tapered, across the band."""
        r = np.asarray(self.case.initial, float) * self.taper
        return CampaignState(0, 0, np.repeat(r[:, None], self.shape[1], axis=1))

    def running_line(self, roughness: np.ndarray) -> np.ndarray:
        """r(x) (nx,) [m]: N_irr averaged across the contact's width (module docstring)."""
        return roughness @ self._running

    def levels(self, roughness: np.ndarray) -> np.ndarray:
        return band_levels(self.running_line(roughness), self.case.cell_length, self.case.bands)

    def passage_wear(self, roughness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the weighted wear of one passage (nx, ny) [m], the force rms per speed (speeds,))."""
        done = self.passages.run(self.running_line(roughness))
        total = np.zeros(self.shape)
        for passage, weight in zip(done, self.case.weight_fractions):
            total += weight * passage.depth
        contacts = [p.contact for p in done if p.contact is not None]
        self.last_contact = contacts[-1] if contacts else None
        return total, np.array([p.force_rms for p in done])

    def step(self, state: CampaignState) -> tuple[CampaignState, UpdateRecord]:
        """One update from ``state``."""
        case = self.case
        start = time.perf_counter()
        before = self.levels(state.roughness)
        wear, rms = self.passage_wear(state.roughness)
        uniform = wear.mean(axis=0)
        increment = lowpass(wear - uniform, case.cell_length, case.cutoff_wavelength)
        increment *= self.taper[:, None]
        peak = float(np.max(np.abs(increment)))
        n = case.max_passages if peak == 0.0 else int(min(max(math.floor(case.max_depth_increment / peak), 1),
                                                          case.max_passages))
        if case.target_passages is not None:
            n = min(n, case.target_passages - state.passages)
        roughness = state.roughness - n * increment
        after = self.levels(roughness)
        growth = (after - before) / n * PASSAGES_PER_RATE
        new = CampaignState(state.update + 1, state.passages + n, roughness)
        record = UpdateRecord(new.update, n, new.passages, roughness, n * wear, n * uniform, after,
                              growth, rms, time.perf_counter() - start)
        return new, record

    def done(self, state: CampaignState) -> bool:
        """Whether the campaign ends at ``state``: its updates, or its tonnage, reached."""
        target = self.case.target_passages
        return state.update >= self.case.updates or (target is not None and state.passages >= target)

    def run(self, state: CampaignState, on_update=None) -> CampaignState:
        """Updates from ``state`` until :meth:`done`; ``on_update(record)`` after each."""
        while not self.done(state):
            state, record = self.step(state)
            if on_update is not None:
                on_update(record)
        return state
