"""Peaks of one history matched to the truth, to the model's own linearization and to that
linearization as the history's integrator rings it (``docs/identification.md`` explains the three
comparisons, the search band and the combination tones)."""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np

from flexchain.linearize.identify import Match, find_peaks, mark_combinations, match_peaks
from flexchain.linearize.signals import SIGNAL_KINDS, measured_angles, response_signals
from flexchain.sim.history import TimeHistory
from flexchain.sim.integrators import get_method
from flexchain.sim.status import status_with
from flexchain.truth.solve import natural_frequencies, sweep

#: Default polynomial degree removed from every channel (:func:`linearize.identify.find_peaks`):
#: cubic, so that a slow articulation's rigid motion does not leak into the lowest mode.
DEFAULT_DETREND = 3
#: Default relative distance within which a peak matches a truth frequency.
DEFAULT_RTOL = 0.05
#: A run whose reference angles move the truth by more than this (relative, any of the
#: frequencies compared) is not compared with the truth at one configuration.
MAX_TRUTH_DRIFT = 1e-3
#: Reference-angle samples along a run at which the truth is evaluated for that check.
DRIFT_SAMPLES = 33
#: Peaks the search above the compared band (for the parents of combination tones) keeps.
WIDE_PEAKS = 64


def run_fields(hist: TimeHistory) -> dict:
    """The integrator settings a history records: ``method`` (None if unknown), ``step``,
    ``rho_inf`` and ``stages`` (None where the method has none)."""
    st, sv = hist.settings, hist.stats
    return {"method": st.get("integrator"), "step": st.get("step") or sv.get("h"),
            "rho_inf": st.get("rho_inf", sv.get("rho_inf", 1.0)),
            "stages": st.get("stages", sv.get("stages"))}


def integrator_frequencies(omega, hist: TimeHistory) -> np.ndarray:
    """``omega`` as the history's integrator rings it (the integrator's own
    ``ringing_frequencies`` with the step, rho_inf and stages the history records)."""
    run = run_fields(hist)
    if run["method"] is None:
        return np.asarray(omega, dtype=float)
    return get_method(run.pop("method")).ringing_frequencies(omega, **run)


@dataclass(frozen=True)
class RecordBand:
    """What a record can resolve.

    Attributes
    ----------
    nyquist : float
        pi / (output interval) (rad/s).
    top : float or None
        The highest frequency the run rings at: the model's ``max_frequency_rad_s`` (its
        settings) through the integrator, and never above generalized-alpha's pi/h; None
        where neither is known.
    alias_free : float
        Below this no alias of a line up to ``top`` can fall (rad/s): the Nyquist frequency
        where ``top`` is below it, else ``2 nyquist - top`` (0 if that is negative).
    fixed_step : bool
        The record holds every step of a fixed-step method: a denser record needs a shorter
        step, not a shorter output interval.
    folded : tuple of float or None
        In a record of every fixed step, where each of the model's modes that the integrator
        rings above the Nyquist frequency shows up (rad/s; :func:`folded_lines`), when the
        history states the model's spectrum (``model_frequencies_rad_s``); None otherwise.
        Such a record resolves its band: every line's place is known.
    """

    nyquist: float
    top: float | None
    alias_free: float
    fixed_step: bool = False
    folded: tuple | None = None

    @property
    def resolves(self) -> bool:
        # (a record of every generalized-alpha step has top = Nyquist = pi/h, up to rounding)
        return self.folded is not None or (self.top is not None
                                           and self.top <= self.nyquist * (1.0 + 1e-9))

    def warning(self) -> str | None:
        """Why the record cannot resolve the band (None if it can)."""
        if self.top is None:
            return ("the model does not state the highest frequency it rings at: lines "
                    f"above the record's Nyquist frequency {self.nyquist:.4g} rad/s could alias")
        if self.resolves:
            return None
        denser = (f"--step <= {np.pi / self.top:.3g} s: the outputs fall on the steps" if
                  self.fixed_step else f"--dt-out <= {np.pi / self.top:.3g} s")
        return (f"the record's Nyquist frequency {self.nyquist:.4g} rad/s is below the "
                f"{self.top:.4g} rad/s the model rings at: lines above {self.alias_free:.4g} rad/s "
                f"may be aliases and are listed apart (alias_rad_s); record more densely ({denser})")


def record_band(hist: TimeHistory, max_frequency: float | None = None) -> RecordBand:
    """The :class:`RecordBand` of ``hist`` (``max_frequency``: rad/s, default the model's
    ``max_frequency_rad_s`` in its settings, :meth:`flexchain.sim.base.Model.max_frequency`)."""
    t = np.asarray(hist.t, dtype=float)
    if t.size < 2:
        raise ValueError("hist: a record of fewer than 2 samples has no frequency band")
    nyq = np.pi * (t.size - 1) / (t[-1] - t[0])
    w = hist.settings.get("max_frequency_rad_s") if max_frequency is None else max_frequency
    top = None
    if w is not None and np.isfinite(w) and w > 0:
        top = float(integrator_frequencies([w], hist)[0])
    if hist.settings.get("integrator") == "generalized-alpha":
        # a fixed-step map rings only below pi/h (NaN above: its principal roots are real)
        step = hist.settings.get("step") or hist.stats.get("h")
        if step:
            top = np.pi / step if top is None or not np.isfinite(top) else min(top, np.pi / step)
    if top is not None and not np.isfinite(top):
        top = None
    if top is None or top <= nyq * (1.0 + 1e-9):
        free = nyq
    else:
        free = max(0.0, 2.0 * nyq - top)
    run = run_fields(hist)
    step = run["step"]
    fixed = bool(step) and bool(abs((t[-1] - t[0]) / (t.size - 1) - step) <= 1e-6 * step)
    spectrum = hist.settings.get("model_frequencies_rad_s")
    folded = None
    if fixed and spectrum is not None and top is not None and top > nyq * (1.0 + 1e-9):
        folded = tuple(float(w) for w in folded_lines(spectrum, **run))
        free = nyq
    return RecordBand(nyquist=float(nyq), top=top, alias_free=float(free), fixed_step=fixed,
                      folded=folded)


def folded_lines(omega, method: str, step: float, rho_inf: float = 1.0,
                 stages: int | None = None) -> np.ndarray:
    """Where a record of every step of the fixed-step ``method`` shows the modes ``omega``
    (rad/s) that it rings above the Nyquist frequency pi/h: their phase per step
    ``phi = omega_ringing h``, folded into [0, pi], over h.  (A method without numerical
    damping, such as Gauss-Legendre, rings a stiff mode at the continuous phase of its Pade
    map, so a step set by the band folds the stiff modes to anywhere in it.)  Modes the
    integrator damps without ringing (NaN) are left out; ascending."""
    ring = get_method(method).ringing_frequencies(np.asarray(omega, dtype=float), step=step,
                                                  rho_inf=rho_inf, stages=stages)
    ring = ring[np.isfinite(ring)]
    phi = ring * step
    phi = phi[phi > np.pi * (1.0 + 1e-9)]
    return np.sort(np.abs((phi + np.pi) % (2.0 * np.pi) - np.pi) / step)


def folded_collision(folded, truth, bin_width: float, nyquist: float) -> str | None:
    """Why a record cannot tell a compared frequency from a folded stiff mode (None if it
    can): a folded line (:func:`folded_lines`) within two FFT bins of one of ``truth``."""
    tr = np.asarray(truth, dtype=float)
    hits = [(k, w) for k, f in enumerate(tr) for w in (() if folded is None else folded)
            if abs(w - f) <= 2.0 * bin_width]
    if not hits:
        return None
    k, w = hits[0]
    return (f"a stiff mode the integrator rings above the Nyquist frequency {nyquist:.4g} "
            f"rad/s folds to {w:.5g} rad/s, within two FFT bins of compared frequency {k + 1} "
            f"({tr[k]:.5g} rad/s): the record cannot tell them apart (another --step moves it)")


def truth_drift(hist: TimeHistory, truth, count: int) -> str | None:
    """Why a run's peaks cannot be compared with the truth ``truth`` at one configuration
    (None if they can): its reference angles moved the lowest ``count`` truth frequencies by
    more than :data:`MAX_TRUTH_DRIFT` (the truth at :data:`DRIFT_SAMPLES` samples of the
    run's angles against ``truth``)."""
    ref = np.asarray(hist.joint_angles, dtype=float)[:, 1:]
    if ref.shape[1] == 0 or ref.shape[0] < 2:
        return None
    idx = np.unique(np.linspace(0, ref.shape[0] - 1, DRIFT_SAMPLES).astype(int))
    tr = sweep(hist.chain, ref[idx], count=count).frequencies
    t0 = np.asarray(truth, dtype=float)[:count]
    change = float(np.max(np.abs(tr - t0) / t0))
    if change <= MAX_TRUTH_DRIFT:
        return None
    moved = float(np.degrees(np.max(np.ptp(ref, axis=0))))
    return (f"the reference angles moved by up to {moved:.3g} deg during the run, which moves the "
            f"truth by up to {change:.2g} (above {MAX_TRUTH_DRIFT:.0e}): a single comparison "
            "with the truth at one configuration does not apply (peak_relative_error left "
            f"out; a run of {MIN_WINDOWS} windows of {_window():g} s or more is compared window "
            "by window: see also flexchain scene slow-sweep)")


def _window() -> float:
    from flexchain.linearize.sweeps import DEFAULT_WINDOW
    return DEFAULT_WINDOW


def in_rad_s(label: str, peaks) -> str:
    """A combination label of :func:`~flexchain.linearize.identify.mark_combinations`
    (``"f3 - f2"``: indices into ``peaks``) with the frequencies written out (rad/s)."""
    if not re.search(r"f\d+", label):
        return label
    return re.sub(r"f(\d+)", lambda m: f"{peaks[int(m.group(1))].frequency:.6g}", label) + " rad/s"


def _tones_from_above(t, x, peaks, band: RecordBand, low_top: float, min_snr, detrend):
    """Flag the peaks below ``low_top`` that are combination tones of lines above it (a
    difference of two higher modes falls anywhere): a search of the whole alias-free band,
    its tones marked, each matched to a peak found here (within both uncertainties)."""
    top = band.alias_free if band.top is None else min(band.alias_free, band.top)
    if not peaks or top <= low_top * 1.05:
        return peaks
    wide = mark_combinations(find_peaks(t, x, max_peaks=WIDE_PEAKS, omega_max=top,
                                        min_snr=min_snr, detrend=detrend))
    out = []
    for p in peaks:
        q = min((q for q in wide if q.combination), default=None,
                key=lambda q: abs(q.frequency - p.frequency))
        if (not p.combination and q is not None
                and abs(q.frequency - p.frequency) <= 3.0 * (p.uncertainty + q.uncertainty)):
            p = replace(p, combination=in_rad_s(q.combination, wide))
        out.append(p)
    return out


def band_top(truth_next) -> float:
    """Upper end of the search band: the geometric mean of the last truth frequency compared
    and the next one (see the module docstring)."""
    a, b = truth_next[-2], truth_next[-1]
    return float(np.sqrt(a * b))


def check_count(count):
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    return int(count)


def match_modes(peaks, reference, rtol: float = DEFAULT_RTOL):
    """:func:`linearize.identify.match_peaks` that prefers modes to combination tones.

    The peaks not flagged as combination tones are matched first; a reference frequency
    left without a match may then take a flagged peak (a mode that happens to lie on a
    combination of two others within the uncertainties, as omega_4 does on
    omega_1 + omega_3 near theta_2 = 25 deg for unit links), whose flag is then cleared.

    Returns
    -------
    match : Match
    peaks : list of Peak
        ``peaks`` with the flags of the peaks matched in the second round cleared.
    """
    ref = np.asarray(reference, dtype=float)
    modes = [p for p in peaks if not p.combination]
    first = match_peaks(modes, ref, rtol=rtol)
    missing = [k for k, p in enumerate(first.peak) if p is None]
    tones = [p for p in peaks if p.combination]
    if not missing or not tones:
        return first, list(peaks)
    second = match_peaks(tones, ref[missing], rtol=rtol)
    found = list(first.peak)
    err = first.relative_error.copy()
    cleared = {}
    for k, p in zip(missing, second.peak):
        if p is not None:
            found[k] = replace(p, combination="")
            err[k] = (p.frequency - ref[k]) / ref[k]
            cleared[id(p)] = found[k]
    out = [cleared.get(id(p), p) for p in peaks]
    unmatched = tuple(p for p in out if p not in found)
    return Match(truth=ref, peak=tuple(found), relative_error=err, unmatched_peaks=unmatched), out


@dataclass(frozen=True)
class Identification:
    """Frequencies identified from one history, matched to the truth and to the model.

    Attributes
    ----------
    model : str
    peaks : list of Peak
        Every peak found in the band, ascending; harmonics and combination tones flagged
        (``Peak.combination``, the parents' frequencies written out: :func:`in_rad_s`) and
        not matched.
    truth : Match
        Peaks matched to the first ``count`` truth frequencies.
    linearized : Match or None
        Peaks matched to the model's own linearized frequencies.
    discrete : Match or None
        Peaks matched to the linearized frequencies mapped through the integrator.
    signals : list of str
        Channels read.
    bin_width : float
        2 pi / duration (rad/s): the resolution the interpolation improves on.
    angles : ndarray or None
        Measured mean reference angles theta_2..theta_n (:func:`measured_angles`, rad).
    status : str
        The history's status (a failed run is identified on what it computed) with the
        :attr:`warnings` (:func:`flexchain.sim.status.status_with`).
    band : RecordBand or None
        What the record resolves (:func:`record_band`).
    aliases : list of Peak
        Peaks above ``band.alias_free`` in a record that cannot resolve the band, or on a
        folded stiff mode (``band.folded``): possibly aliases, never among :attr:`peaks`.
    warnings : tuple of str
        Why the comparison is not to be trusted: the record cannot resolve the band, the
        reference angles moved (:func:`truth_drift`).
    """

    model: str
    peaks: list
    truth: Match
    linearized: Match | None = None
    discrete: Match | None = None
    signals: list = field(default_factory=list)
    bin_width: float = float("nan")
    angles: np.ndarray | None = None
    status: str = "ok"
    band: RecordBand | None = None
    aliases: list = field(default_factory=list)
    warnings: tuple = ()

    @property
    def modes(self) -> list:
        """The peaks that are not harmonics or combination tones, ascending."""
        return [p for p in self.peaks if not p.combination]

    @property
    def peaks_rad_s(self) -> list:
        """The identified natural frequencies (combination tones left out), ascending."""
        return [p.frequency for p in self.modes]

    def to_dict(self) -> dict:
        d = {"model": self.model, "status": self.status, "signals": list(self.signals),
             "bin_width_rad_s": self.bin_width,
             "measured_theta_rad": None if self.angles is None else self.angles.tolist(),
             "peaks_rad_s": self.peaks_rad_s,
             "peak_uncertainty_rad_s": [p.uncertainty for p in self.modes],
             "combination_tones": [{"frequency_rad_s": p.frequency, "of": p.combination}
                                   for p in self.peaks if p.combination],
             "alias_rad_s": [p.frequency for p in self.aliases],
             "warnings": list(self.warnings),
             "truth": self.truth.to_dict()}
        if self.band is not None:
            d["nyquist_rad_s"] = self.band.nyquist
            d["band_top_rad_s"] = self.band.top
        if self.linearized is not None:
            d["linearized"] = self.linearized.to_dict()
        if self.discrete is not None:
            d["discrete"] = self.discrete.to_dict()
        return d


def identify(hist: TimeHistory, count: int = 4, *, truth=None, linearized=None,
             kinds=SIGNAL_KINDS, rtol: float = DEFAULT_RTOL, detrend: int = DEFAULT_DETREND,
             min_snr: float = 100.0) -> Identification:
    """Identify the lowest ``count`` frequencies of a history and compare them.

    Parameters
    ----------
    hist : TimeHistory
    count : int
        How many of the lowest frequencies are compared.
    truth : array or "measured", optional
        At least ``count + 1`` truth frequencies (rad/s); default the exact chain of
        ``hist.chain`` at its reference angles (:func:`truth.solve.natural_frequencies`);
        ``"measured"``: the exact chain at the history's measured mean angles.
    linearized : array, optional
        The model's own linearized frequencies (rad/s, ascending); also mapped through the
        history's integrator (:func:`integrator_frequencies`).
    kinds : sequence
        Signal groups (:func:`response_signals`).
    rtol, detrend, min_snr
        Match tolerance (:func:`linearize.identify.match_peaks`), detrend degree and
        detection threshold (:func:`linearize.identify.find_peaks`).

    Returns
    -------
    Identification
    """
    count = check_count(count)
    t, x, names = response_signals(hist, kinds)
    band = record_band(hist)
    angles = measured_angles(hist) if hist.chain.n > 1 else None
    if truth is None:
        tr = natural_frequencies(hist.chain, count=count + 1).frequencies
    elif isinstance(truth, str):
        if truth != "measured" or angles is None:
            raise ValueError(f"truth must be frequencies or 'measured' (n >= 2 links), got {truth!r}")
        tr = sweep(hist.chain, angles[None, :], count=count + 1).frequencies[0]
    else:
        tr = np.asarray(truth, dtype=float)
    if tr.size < count + 1:
        raise ValueError(f"truth must hold at least count + 1 = {count + 1} frequencies, got {tr.size}")
    top = band_top(tr[:count + 1])
    found = mark_combinations(find_peaks(t, x, max_peaks=4 * count + 8, omega_max=top,
                                         min_snr=min_snr, detrend=detrend))
    found = [replace(p, combination=in_rad_s(p.combination, found)) for p in found]
    # never list an alias: in a record that cannot resolve the band, lines above the
    # alias-free limit are set apart; in a record of every fixed step, the folded stiff modes
    bins = 2 * np.pi / (t[-1] - t[0] + (t[1] - t[0]))
    if band.folded:
        aliases = [p for p in found
                   if any(abs(p.frequency - w) <= 3.0 * p.uncertainty + bins for w in band.folded)]
    else:
        aliases = [p for p in found if p.frequency > band.alias_free] if not band.resolves else []
    peaks = _tones_from_above(t, x, [p for p in found if p not in aliases], band, top,
                              min_snr, detrend)
    truth_match, peaks = match_modes(peaks, tr[:count], rtol)
    warnings = tuple(w for w in (band.warning(),
                                 folded_collision(band.folded, tr[:count], bins, band.nyquist)) if w)
    lin = disc = None
    if linearized is not None:
        lw = np.asarray(linearized, dtype=float)[:count]
        lin = match_modes(peaks, lw, rtol)[0]
        disc = match_modes(peaks, integrator_frequencies(lw, hist), rtol)[0]
    return Identification(model=hist.model, peaks=peaks, truth=truth_match,
                          linearized=lin, discrete=disc, signals=names,
                          bin_width=bins, angles=angles,
                          status=status_with(hist.status, warnings), band=band,
                          aliases=aliases, warnings=warnings)




#: Fewest windows of :data:`flexchain.linearize.sweeps.DEFAULT_WINDOW` for which a run whose
#: angles moved is compared window by window.
MIN_WINDOWS = 3


def _compare_by_window(hist: TimeHistory, count: int):
    """A :class:`~flexchain.linearize.sweeps.SweepIdentification` of a run whose angles moved
    (each window against the truth at its own angles), or None if the run is shorter than
    :data:`MIN_WINDOWS` windows of the default length."""
    from flexchain.linearize.sweeps import identify_sweep

    if hist.chain.n < 2 or hist.t[-1] - hist.t[0] < MIN_WINDOWS * _window():
        return None
    return identify_sweep(hist, _window(), count=count)


def frequency_summary(hist: TimeHistory, count: int = 4, amplitude: float | None = None) -> dict:
    """What ``flexchain simulate --json`` reports of a history's frequencies.

    ``peaks_rad_s``: the identified natural frequencies below the search band's top
    (combination tones and possible aliases left out), ascending, with
    ``peak_uncertainty_rad_s``; ``combination_rad_s`` (with ``combination_of``) and
    ``alias_rad_s``: the lines set apart; ``truth_rad_s``: the lowest ``count`` frequencies of
    the exact chain at the run's reference angles (its initial configuration);
    ``peak_relative_error``: per truth frequency, the matched peak's relative error (None if
    unmatched, and for every one where the angles moved: :func:`truth_drift`; such a run, if
    it lasts :data:`MIN_WINDOWS` windows, is compared window by window with the truth at each
    window's angles instead, in ``sweep``, held to the sweep's tolerance:
    :meth:`~flexchain.linearize.sweeps.SweepIdentification.misses`);
    ``nyquist_rad_s`` and ``band_top_rad_s`` (:func:`record_band`).  ``identification`` is
    ``"ok"`` or why not: too short a record (no peaks), or the ``warnings``, each a reason the
    comparison is not to be trusted (a record that cannot resolve the band, moving angles, an
    initial bend ``amplitude`` (m) beyond the small-deflection range:
    :func:`flexchain.linearize.validity.amplitude_warning`).
    """
    from flexchain.linearize.validity import amplitude_warning

    count = check_count(count)
    truth = natural_frequencies(hist.chain, count=count + 1).frequencies
    out = {"truth_rad_s": truth[:count].tolist(), "peaks_rad_s": [], "peak_uncertainty_rad_s": [],
           "combination_rad_s": [], "combination_of": [], "alias_rad_s": [],
           "peak_relative_error": [None] * count, "identification": "ok", "warnings": []}
    try:
        idf = identify(hist, count, truth=truth)
    except ValueError as exc:  # too short a record: no peaks, and none wrong
        out["identification"] = str(exc)
        return out
    warnings = list(idf.warnings)
    out["peaks_rad_s"] = idf.peaks_rad_s
    out["peak_uncertainty_rad_s"] = [p.uncertainty for p in idf.modes]
    tones = sorted((p for p in idf.peaks if p.combination), key=lambda p: p.frequency)
    out["combination_rad_s"] = [p.frequency for p in tones]
    out["combination_of"] = [p.combination for p in tones]
    out["alias_rad_s"] = [p.frequency for p in idf.aliases]
    out["nyquist_rad_s"], out["band_top_rad_s"] = idf.band.nyquist, idf.band.top
    drift = truth_drift(hist, truth, count)
    if drift:
        sweep_result = _compare_by_window(hist, count)
        if sweep_result is None:
            warnings.append(drift)
        else:
            out["sweep"] = sweep_result.to_dict()
            warnings += sweep_result.misses()
    else:
        out["peak_relative_error"] = [None if not np.isfinite(e) else float(e)
                                      for e in idf.truth.relative_error]
    bend = amplitude_warning(hist.chain, amplitude)
    if bend:
        warnings.append(bend)
    out["warnings"] = warnings
    out["identification"] = status_with(None, warnings)
    return out


#: Relative uncertainty that :func:`identify` states for the fundamental, times (omega_1 T)^2:
#: 0.062, 0.068 and 0.060 on amm and ANCF records of 5, 20 and 10 s at theta_2 = 45 deg
#: (2-link unit chain); the higher modes' uncertainties are smaller, and the measured errors
#: against the model's own discrete frequencies stay below the stated uncertainties.
RESOLUTION_C = 0.07


#: The floor of identified free-vibration frequencies against the model's own discrete ones
#: from a bend of 1e-6 of the chain's length (the trade studies' free vibration), whatever the
#: record's length: at most 1.2e-7 measured (mode 2 of the 2-link chain at 30 deg with a tip
#: mass 0.3, 40 s; 6.9e-8 on the chain at 45 deg, 20 s), `benchmarks/bench_amplitude_floor.py`.
#: Above it lies the bend's own frequency shift, chain-dependent: ~A^2 on the chain at 45 deg
#: (1.1e-6 from the default bend of 1e-4, 4.1e-6 from 2e-4: the 4e-6 once taken for a floor
#: of the method), about linear in A on the tip-mass chain's mode 2 (1.4e-6 from 1e-5).
IDENTIFICATION_FLOOR = 2e-7
#: Bins (2 pi / T) two neighbouring frequencies must lie apart for :func:`identify` to tell
#: them apart (half the Blackman-Harris main lobe): a 3 s record of a chain whose first two
#: frequencies lie 3.2 rad/s (1.5 bins) apart lost one of them.
RESOLVE_BINS = 4.0


def record_resolution(omega, duration: float) -> float:
    """The relative frequency resolution of a record of ``duration`` seconds of the
    frequencies ``omega`` (rad/s, ascending): ``RESOLUTION_C / (omega_1 T)^2``, the uncertainty
    :func:`identify` states for the fundamental, which bounds the errors of every peak, plus
    :data:`IDENTIFICATION_FLOOR`; inf if two neighbours lie closer than :data:`RESOLVE_BINS`
    bins."""
    w, T = np.atleast_1d(np.asarray(omega, dtype=float)), float(duration)
    if not (np.all(np.isfinite(w)) and w[0] > 0 and np.isfinite(T) and T > 0):
        raise ValueError(f"omega and duration must be > 0, got {omega!r}, {duration!r}")
    if w.size > 1 and np.min(np.diff(w)) * T / (2 * np.pi) < RESOLVE_BINS:
        return float("inf")
    return RESOLUTION_C / (w[0] * T) ** 2 + IDENTIFICATION_FLOOR


def duration_for_resolution(omega, resolution: float) -> float:
    """The shortest record whose :func:`record_resolution` is at most ``resolution`` (s); inf
    below :data:`IDENTIFICATION_FLOOR`."""
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if resolution <= IDENTIFICATION_FLOOR:
        return float("inf")
    T = float(np.sqrt(RESOLUTION_C / (float(resolution) - IDENTIFICATION_FLOOR)) / w[0])
    if w.size > 1:
        T = max(T, RESOLVE_BINS * 2 * np.pi / float(np.min(np.diff(w))))
    return T
