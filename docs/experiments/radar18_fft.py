"""A signal-level reference detector for vehicles (issue 10, radar18): does a windowed FFT
chain with noise, CFAR, peak picking and DOA give fewer detections for far vehicles and
more for near ones than the kernel's cell model?

    PYTHONPATH=$PWD python docs/experiments/radar18_fft.py [--worlds 60] [--seed 0]
        [--classes car "large vehicle"] [--map sum|max] [--angle-bins 64]
        [--vr-res 0.028 0.1] [--walk] [--psf-bins 8] [--check-only]
    PYTHONPATH=$PWD python docs/experiments/radar18_fft.py --worlds 0 --classes \
        --scene 0 1 2 3 4 --scene-steps 40 [--map max]

Figures and what they say: docs/experiments/README.md, radar18 (fed the kernel's scatterers,
the chain gives about the kernel's vehicle counts, RCS means 1-2 dB lower).

A diagnostic, not a change of the radar. The worlds are the calibration's own
(``sim.calibration._placed`` and ``_bare``, the draws of ``object_scans``: ``--worlds`` per
class from generator ``seed + class index``, six steps of two world steps, every scan of
every sensor of the second step). ``sim.world.simulate_scans`` is wrapped: the real kernel
runs as always (so the "kernel" column is exactly ``python -m sim.calibration --worlds N``'s
object rows) and, for each of its scans, the object's scatterers are drawn again with the
kernel's compiled scatterer stage (``kernel._seen``, ``kernel._scatter``; the same law,
a generator of this script's own) and given the kernel's per-scatterer SNR
(``cell_returns``' law: radar equation, power-averaged elevation gain
``extent_gain_db``, the leakage floor ``noise_floor``; the Doppler-smear divisor, 0 for
vehicle outlines) and a Swerling draw of the target's class (``draw_power``'s law: I one
exponential, III the mean of two).

Signal chain, analytically in the FFT domain (no time-domain samples): scatterer k adds
``a_k D_r(dr) D_d(dd) e^{j pi m sin az_k}`` to channel m (12-element lambda/2 ULA) of the
(range, Doppler) cell whose centre is dr range bins (0.15 m) and dd Doppler bins (the
kernel's ``vr_res``, or ``--vr-res``; range bin i at i range_res, Doppler bin j at j vr_res,
the DC bin at 0 m/s) away, over +-``--psf-bins`` cells (``--walk``: the range PSF migrating
over the chirps, ``Chain.cube``); ``D`` the DTFT of
an N-point periodic Hann window normalised to 1 at 0 (N_r 256 range samples, N_d 128
chirps), ``a_k = sqrt(SNR_k f_k G) e^{j phi_k}`` (f_k the Swerling draw, phi_k uniform).
Unit-power complex Gaussian noise per channel cell. Angle: a Hann taper over the 12
channels (``np.hanning(14)[1:-1]``), FFT zero-padded to ``--angle-bins``, scaled by
``1 / sqrt(sum w^2)`` so the noise is unit per angle bin; bins uniform in sin(az) (2 / M).
``G = sum w^2 / (sum w)^2``: a lone point scatterer on a (range, Doppler, angle) bin centre
then has |X|^2 = SNR in its peak cell, the kernel's SNR for it (checked, ``check_psf``).

Detection on the range-Doppler map ``Y = sum_m w_m^2 |x_m|^2 / sum w^2`` (``--map sum``: the
non-coherent sum over the angle bins, Parseval; noise mean 1) or ``max_k |X_k|^2``
(``--map max``, the strongest beam), both noise-normalised:
(a) the kernel's rule: ``Y`` above the design Pfa's threshold of the map's noise law (for
    exponential noise that is the kernel's -ln Pfa; here the Pfa quantile of the map's law,
    by Monte Carlo) and the largest in +-``peak_cells`` (2) cells in range and Doppler;
(b) a 2-D CA-CFAR: ``Y > alpha Z``, Z the mean of the reference cells within +-8 cells in
    range and Doppler outside the +-2 guard cells (264), alpha for the design Pfa (Monte
    Carlo over the map's law with Z's moment-matched gamma law), then 3x3 local maxima.
Per detected range-Doppler cell the angle spectrum's local maxima (inside the field of view)
within ``doa_dynamic_range_db`` (20 dB) of its highest, at most ``max_peaks_per_cell`` (3);
a side peak must also be above -ln Pfa on its own bin. A detection is the object's when the
object's noise-free power in its cell (map) and its angle bin is at least the noise mean
(noise false alarms of the neighbourhood are not the object's, as in the kernel). Its RCS:
the detection (bin-centre range, angle, Doppler; power |X|^2 at its angle bin in SNR units)
through the kernel's own ``measurement.measure`` (the radar equation inverted at the
measured range with the leakage floor added back, plus its range and 1 dB RCS noise).

Output per class and range bin (1 ... 40 m; a scan counts when it has >= 1 detection of the
object, binned by their mean range): detections per scan and mean RCS (dBsm) for the kernel
(these very worlds), the chain with (a) and with (b) for each ``--vr-res``, and RadarScenes'
targets. ``--scene``: the standing scene (``sim.calibration.scene_world(seed, "standing")``,
the front-left sensor), every scatterer of the scan (``SceneCollector``). Not modelled in the
chain: the ground patches in the object worlds, ghosts, the window's noise correlation
between neighbouring cells; range migration only with ``--walk``.
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import argparse
import math
import time

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import numpy as np
from scipy.ndimage import maximum_filter, uniform_filter

import sim.world as world_mod
from sim.calibration import (BINS, CLASSES, COUNT_TARGET, RCS_TARGET, _bare, _in_bin, _placed,
                             scene_world)
from sim.radar import RadarParams
from sim.radar.clutter import ground_scatterers
from sim.radar.kernel import _scatter, _seen, scan_bound, sensor_pose
from sim.radar.measurement import M_COLS, measure
from sim.radar.params import (I_CPI, I_DOA_DR, I_FOV, I_INTERF, I_MAX_RANGE, I_MIN_RANGE,
                              I_PEAK_CELLS, I_PEAKS, I_PN_RANGE, I_RANGE_REF, I_RANGE_RES,
                              I_RCS_REF, I_SENSOR_H, I_SNR_REF, I_VR_MAX, I_VR_RES)
from sim.radar.receiver import D_AZ, D_COLS, D_GHOST, D_POW, D_R, D_VR, extent_gain_db, \
    noise_floor
from sim.radar.scatterers import (C_DVX, C_DVY, C_DZ, C_SIG, C_SW, C_TGT, C_VX, C_VY, C_X,
                                  C_Y, C_Z, N_COLS, hidden, occluders)

N_CH = 12
N_R, N_D = 256, 128
GUARD, REACH = 2, 8  # CA-CFAR guard cells and reference reach (each side, range and Doppler)


def hann_periodic(n: int) -> np.ndarray:
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)


W_ANG = np.hanning(N_CH + 2)[1:-1]
G_ANG = float((W_ANG ** 2).sum() / W_ANG.sum() ** 2)


class Dtft:
    """The normalised DTFT ``D(delta) = sum_n w_n e^{j 2 pi delta n / N} / sum w`` of an
    N-point periodic Hann window, at an offset ``delta`` in bins (1 at 0, 0.5 at +-1, 0 at
    +-2, ...), in closed form: the window is ``0.5 - 0.25 e^{j 2 pi n / N} - 0.25 e^{-j 2 pi
    n / N}``, so D is three geometric sums (checked against the direct sum, ``check_psf``)."""

    def __init__(self, n: int) -> None:
        self.w = hann_periodic(n)
        self.n = n

    def _geo(self, d):
        z = np.exp(2j * np.pi * d / self.n)
        small = np.abs(1.0 - z) < 1e-12
        num = 1.0 - np.exp(2j * np.pi * d)
        return np.where(small, self.n, num / np.where(small, 1.0, 1.0 - z))

    def __call__(self, delta) -> np.ndarray:
        d = np.asarray(delta, dtype=float)
        return (0.5 * self._geo(d) - 0.25 * self._geo(d + 1.0) - 0.25 * self._geo(d - 1.0)) / (
            0.5 * self.n)

    def direct(self, delta) -> np.ndarray:
        ph = np.exp(2j * np.pi * np.multiply.outer(np.asarray(delta, dtype=float),
                                                   np.arange(self.n)) / self.n)
        return ph @ self.w / self.w.sum()


class Chain:
    """One signal-level detector: Doppler bin ``vr_res``, ``map`` sum / max, ``m_ang``
    angle bins, PSF over +-``psf`` cells; thresholds from the design ``pfa``."""

    def __init__(self, P, vr_res: float, mapping: str, m_ang: int, psf: int, pfa: float,
                 seed: int, walk: bool = False) -> None:
        self.P, self.vr_res, self.map, self.m_ang, self.psf = P, vr_res, mapping, m_ang, psf
        self.dr, self.dd = Dtft(N_R), Dtft(N_D)
        self.walk = walk
        self.cpi = P[I_CPI] * P[I_VR_RES] / vr_res
        self.thr_bin = -math.log(pfa)
        self.t_a, self.alpha = map_thresholds(mapping, m_ang, pfa, seed)

    # -- the cube ---------------------------------------------------------------------------
    def cube(self, r, az, vr, amp):
        """Signal cube (range, Doppler, channel) of scatterers at range ``r``, azimuth ``az``,
        radial velocity ``vr`` with complex per-channel amplitude ``amp``; returns it and the
        first range and Doppler bin index of its grid. With ``walk`` a scatterer's range
        moves by ``vr`` times the CPI (``lambda / (2 vr_res)``, the kernel's ``cpi`` at its
        ``vr_res``) over the chirps: its response is ``sum_n w_n D_r(dr + nu (n / N_d -
        1/2)) e^{j 2 pi dd n / N_d} / sum w`` (nu the walk in range bins), the range
        PSF's migration across the Doppler FFT; without it ``D_r(dr) D_d(dd)``."""
        fr = r / self.P[I_RANGE_RES]  # bin i at i range_res, Doppler bin j at j vr_res (DC 0)
        fd = vr / self.vr_res
        nu = vr * self.cpi / self.P[I_RANGE_RES] if self.walk else np.zeros_like(vr)
        wide = self.psf + int(math.ceil(0.5 * np.abs(nu).max()))
        pad = wide + GUARD + REACH + 2
        i0 = int(math.floor(fr.min())) - pad
        j0 = int(math.floor(fd.min())) - pad
        nr = int(math.floor(fr.max())) + pad + 1 - i0
        nd = int(math.floor(fd.max())) + pad + 1 - j0
        cube = np.zeros((nr, nd, N_CH), dtype=complex)
        offs_r = np.arange(-wide, wide + 1)
        offs_d = np.arange(-self.psf, self.psf + 1)
        ir = np.rint(fr).astype(int)[:, None] + offs_r  # (K, 2 wide + 1) range bins
        jd = np.rint(fd).astype(int)[:, None] + offs_d
        wd = self.dd(fd[:, None] - jd)
        steer = np.exp(1j * np.pi * np.multiply.outer(np.sin(az), np.arange(N_CH)))
        tn = np.arange(N_D) / N_D
        wn = self.dd.w / self.dd.w.sum()
        for k in range(r.shape[0]):
            if nu[k] != 0.0:
                lag = fr[k] + nu[k] * (tn - 0.5)  # the scatterer's range bin per chirp
                A = self.dr(lag[None, :] - ir[k][:, None])  # (range offsets, chirps)
                E = wn[:, None] * np.exp(2j * np.pi * np.multiply.outer(tn, fd[k] - jd[k]))
                rd = A @ E
            else:
                rd = np.multiply.outer(self.dr(fr[k] - ir[k]), wd[k])
            blk = amp[k] * rd[:, :, None] * steer[k][None, None, :]
            a, b = ir[k, 0] - i0, jd[k, 0] - j0
            cube[a:a + blk.shape[0], b:b + blk.shape[1]] += blk
        return cube, i0, j0

    def angle_spectrum(self, x):
        """|X_k|^2 over the ``m_ang`` zero-padded angle bins (noise unit per bin) of the
        channel vectors ``x`` (..., N_CH), bins in FFT order (k: sin az = 2 k / M)."""
        X = np.fft.fft(x * W_ANG, n=self.m_ang, axis=-1) / math.sqrt((W_ANG ** 2).sum())
        return np.abs(X) ** 2

    def rd_map(self, x):
        if self.map == "sum":
            return (np.abs(x) ** 2 @ (W_ANG ** 2)) / (W_ANG ** 2).sum()
        return self.angle_spectrum(x).max(axis=-1)

    # -- detection --------------------------------------------------------------------------
    def detect(self, r, az, vr, snr, sw, rng, cfar: bool):
        """Detections of the object's scatterers: rows (range, azimuth, vr, power)."""
        f = np.where(sw == 1, rng.exponential(1.0, sw.shape),
                     np.where(sw == 3, 0.5 * (rng.exponential(1.0, sw.shape)
                                              + rng.exponential(1.0, sw.shape)), 1.0))
        amp = np.sqrt(snr * f * G_ANG) * np.exp(2j * np.pi * rng.random(sw.shape))
        sig, i0, j0 = self.cube(r, az, vr, amp)
        noise = (rng.standard_normal(sig.shape) + 1j * rng.standard_normal(sig.shape))
        x = sig + noise * math.sqrt(0.5)
        Y, Ys = self.rd_map(x), self.rd_map(sig)
        if cfar:
            side, inner = 2 * REACH + 1, 2 * GUARD + 1
            tot = uniform_filter(Y, side, mode="constant") * side * side
            gin = uniform_filter(Y, inner, mode="constant") * inner * inner
            Z = (tot - gin) / (side * side - inner * inner)
            hit = (Y > self.alpha * Z) & (Y == maximum_filter(Y, 3, mode="constant"))
        else:
            w = 2 * int(self.P[I_PEAK_CELLS]) + 1
            hit = (Y > self.t_a) & (Y == maximum_filter(Y, w, mode="constant"))
        hit &= Ys >= 1.0  # the object's own cells
        out = []
        floor = 10.0 ** (-self.P[I_DOA_DR] / 10.0)
        u_max = math.sin(self.P[I_FOV])
        k_idx = np.fft.fftfreq(self.m_ang) * self.m_ang
        u = 2.0 * k_idx / self.m_ang
        for a, b in zip(*np.nonzero(hit), strict=True):
            p = self.angle_spectrum(x[a, b])
            ps = self.angle_spectrum(sig[a, b])
            loc = (p > np.roll(p, 1)) & (p >= np.roll(p, -1)) & (np.abs(u) <= u_max)
            cand = np.flatnonzero(loc)
            if not cand.size:
                continue
            cand = cand[np.argsort(-p[cand])]
            top = p[cand[0]]
            kept = 0
            for k in cand:
                if kept >= int(self.P[I_PEAKS]) or p[k] < floor * top:
                    break
                if kept and p[k] < self.thr_bin:
                    break
                kept += 1
                if ps[k] < 1.0:
                    continue
                out.append(((i0 + a) * self.P[I_RANGE_RES], math.asin(u[k]),
                            (j0 + b) * self.vr_res, p[k]))
        return np.array(out).reshape(-1, 4)


def map_thresholds(mapping: str, m_ang: int, pfa: float, seed: int, n: int = 2_000_000):
    """The map's noise law by Monte Carlo (``n`` cells of unit complex noise per channel):
    its Pfa quantile (rule a) and the CA-CFAR's alpha for ``(2 REACH + 1)^2 - (2 GUARD +
    1)^2`` reference cells (Z gamma with the mean of that many cells' mean and variance)."""
    rng = np.random.default_rng(seed)
    ys = []
    for _ in range(n // 250_000):
        x = (rng.standard_normal((250_000, N_CH)) + 1j * rng.standard_normal((250_000, N_CH)))
        x *= math.sqrt(0.5)
        if mapping == "sum":
            ys.append((np.abs(x) ** 2 @ (W_ANG ** 2)) / (W_ANG ** 2).sum())
        else:
            X = np.fft.fft(x * W_ANG, n=m_ang, axis=-1) / math.sqrt((W_ANG ** 2).sum())
            ys.append((np.abs(X) ** 2).max(axis=-1))
    y = np.sort(np.concatenate(ys))
    t_a = float(np.quantile(y, 1.0 - pfa))
    n_ref = (2 * REACH + 1) ** 2 - (2 * GUARD + 1) ** 2
    mu, var = y.mean(), y.var() / n_ref
    z = rng.gamma(mu * mu / var, var / mu, 20_000)

    def pf(alpha):
        return float(np.mean(1.0 - np.searchsorted(y, alpha * z) / y.size))

    lo, hi = 0.5 * t_a / mu, 2.0 * t_a / mu
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pf(mid) > pfa else (lo, mid)
    return t_a, 0.5 * (lo + hi)


def check_psf(chain: Chain) -> list[str]:
    """The PSF and the normalisation, on lone point scatterers without noise (asserts)."""
    P = chain.P
    dr, vres = P[I_RANGE_RES], chain.vr_res
    lines = []
    s = 1000.0
    walk, chain.walk = chain.walk, False  # the normalisation: a point at rest in range
    for k_ang in (0, 5, -11):
        u = 2.0 * k_ang / chain.m_ang
        r, vr = np.array([100 * dr]), np.array([3 * vres])
        amp = np.array([math.sqrt(s * G_ANG)])
        sig, i0, j0 = chain.cube(r, np.array([math.asin(u)]), vr, amp)
        p = chain.angle_spectrum(sig)
        a, b, k = np.unravel_index(np.argmax(p), p.shape)
        assert (i0 + a, j0 + b) == (100, 3), "lone point not in its own cell"
        assert abs(p[a, b, k] - s) < 1e-9 * s, f"peak cell {p[a, b, k]} != SNR {s}"
        assert abs(k_ang % chain.m_ang - k) == 0
        # the range-Doppler neighbours of the peak: Hann 1 bin off -6.02 dB, 2 bins off 0
        for da, want in ((1, 0.25), (2, 0.0)):
            assert abs(p[a + da, b, k] / s - want) < 1e-9 and abs(p[a, b + da, k] / s - want) < 1e-9
    d = np.linspace(-9.0, 9.0, 721)
    assert np.allclose(chain.dr(d), chain.dr.direct(d), atol=1e-12)
    assert np.allclose(chain.dd(d), chain.dd.direct(d), atol=1e-12)
    if walk:  # a point walking at 5 m/s radially: its peak loss and energy ratio
        chain.walk = True
        r = np.array([100 * dr])
        for v in (5.0, -5.0):
            fd = round(v / vres) * vres  # on a Doppler bin centre
            sig = chain.cube(r, np.zeros(1), np.array([fd]), np.ones(1))[0][..., 0]
            chain.walk = False
            still = chain.cube(r, np.zeros(1), np.array([fd]), np.ones(1))[0][..., 0]
            chain.walk = True
            e_w, e_s = (np.abs(sig) ** 2).sum(), (np.abs(still) ** 2).sum()
            lines.append(f"walk at {v:+g} m/s ({abs(v) * chain.cpi / dr:.1f} range bins): "
                         f"peak {10 * math.log10((np.abs(sig) ** 2).max()):.2f} dB, energy "
                         f"{10 * math.log10(e_w / e_s):+.2f} dB against no walk")
    for off in (0.5, 1.0, 2.0):
        g = abs(chain.dr(np.array([off]))[0]) ** 2
        lines.append(f"range PSF {off:g} bin off: {10 * math.log10(max(g, 1e-30)):.2f} dB")
    r = np.array([100.5 * dr])  # half a range bin off: two equal cells
    sig = chain.cube(r, np.zeros(1), np.zeros(1), np.array([math.sqrt(s * G_ANG)]))[0]
    p = chain.angle_spectrum(sig)[..., 0]
    top2 = np.sort(p.ravel())[-2:] / s
    assert abs(top2[0] - top2[1]) < 1e-9
    lines.append(f"half a bin off in range: the two cells at {10 * math.log10(top2[1]):.2f} dB "
                 f"each (Hann scalloping); map '{chain.map}' Pfa threshold {chain.t_a:.3f} "
                 f"(mean-1 units, {10 * math.log10(chain.t_a):.2f} dB), CA alpha "
                 f"{chain.alpha:.3f}; G = {G_ANG:.5f}")
    # a lone point at the kernel's threshold: Pd of the kernel's rule vs the chain's map
    rng = np.random.default_rng(1)
    for snr_db in (9.6, 12.6, 15.6):
        sn = 10 ** (snr_db / 10)
        nk = 20000
        kern = np.abs(math.sqrt(sn) + (rng.standard_normal(nk) + 1j * rng.standard_normal(nk))
                      * math.sqrt(0.5)) ** 2 > -math.log(1e-4)
        x = math.sqrt(sn * G_ANG) * np.ones((nk, N_CH)) + (
            rng.standard_normal((nk, N_CH)) + 1j * rng.standard_normal((nk, N_CH))) * math.sqrt(0.5)
        ch = chain.rd_map(x) > chain.t_a
        lines.append(f"lone point (Swerling 0) at SNR {snr_db:.1f} dB: Pd kernel {kern.mean():.2f},"
                     f" chain map '{chain.map}' {ch.mean():.2f}")
    return lines


class Collector:
    """Wraps ``simulate_scans``: the kernel's scans as always, and per scan the chain's."""

    def __init__(self, params: RadarParams, chains, rng) -> None:
        self.params, self.chains, self.rng = params, chains, rng
        self.real = world_mod.simulate_scans
        self.active = False
        self.kernel: list[tuple[float, int, np.ndarray]] = []
        self.chain: dict = {c: [] for c in chains}
        self.timing = 0.0

    def __call__(self, params, targets, req, rng, *args, **kw):
        scans = self.real(params, targets, req, rng, *args, **kw)
        if not self.active:
            return scans
        for s in scans:
            m = s.actor == 0
            if m.any():
                self.kernel.append((float(s.range_sc[m].mean()), int(m.sum()), s.rcs[m]))
        t0 = time.perf_counter()
        self._chain(params, targets, req)
        self.timing += time.perf_counter() - t0
        return scans

    def _chain(self, params, targets, req):
        P, mount = params._packed, params._mount
        tab = targets.tables()
        tc = tab.constants
        n_scans, m_t = req.t.shape[0], len(targets)
        obj = int(np.flatnonzero(np.asarray(targets.actor) == 0)[0])
        boxes = np.ascontiguousarray(req.box, dtype=float).reshape(n_scans, m_t, 5)
        vel = np.ascontiguousarray(req.vel, dtype=float).reshape(n_scans, m_t, 2)
        arc = np.ascontiguousarray(req.arc, dtype=float)
        ego = np.column_stack([req.ex, req.ey, req.eyaw, req.ev, req.ew]).astype(float)
        B = np.empty((4000, N_COLS))
        for s in range(n_scans):
            mt = mount[int(req.mount[s])]
            sx, sy, syaw, svx, svy = sensor_pose(mt, ego[s])
            cand = _seen(boxes[s], sx, sy, syaw, P)
            cand = cand[cand == obj]
            if not cand.size:
                continue
            n = _scatter(B, boxes[s], vel[s], arc[s], cand, sx, sy, tc, P, self.rng)
            sc = scatterer_snr(B[:n], sx, sy, syaw, svx, svy, P)
            if sc is None:
                continue
            for c in self.chains:
                for cfar in (False, True):
                    det = c.detect(*sc, self.rng, cfar)
                    if det.shape[0]:
                        rcs = measured_rcs(det, mt, ego[s], P, self.rng)
                        self.chain[c].append((cfar, float(det[:, 0].mean()), det.shape[0],
                                              rcs))


def scatterer_snr(B, sx, sy, syaw, svx, svy, P):
    """Per scatterer in range and field of view: range, azimuth, radial velocity, mean SNR
    (linear; ``cell_returns``' law) and Swerling case; None if there are none."""
    dx, dy = B[:, C_X] - sx, B[:, C_Y] - sy
    r = np.hypot(dx, dy)
    az = np.angle(np.exp(1j * (np.arctan2(dy, dx) - syaw)))
    ok = ((r >= P[I_MIN_RANGE]) & (r <= P[I_MAX_RANGE]) & (np.abs(az) <= P[I_FOV])
          & (B[:, C_SIG] > 0))
    if not ok.any():
        return None
    B, dx, dy, r, az = B[ok], dx[ok], dy[ok], r[ok], az[ok]
    vr = ((B[:, C_VX] - svx) * dx + (B[:, C_VY] - svy) * dy) / r
    vr = np.clip(vr, -P[I_VR_MAX], P[I_VR_MAX])
    base = 10.0 ** ((P[I_SNR_REF] - P[I_RCS_REF] - P[I_INTERF]) / 10.0)
    snr = np.empty(r.shape[0])
    for i in range(r.shape[0]):
        g = extent_gain_db(B[i, C_Z], B[i, C_DZ], r[i], P)
        sm = abs(B[i, C_DVX] * dx[i] + B[i, C_DVY] * dy[i]) / r[i]
        snr[i] = (base * B[i, C_SIG] * 10.0 ** (g / 10.0) * (P[I_RANGE_REF] / r[i]) ** 4
                  / max(1.0, sm / P[I_VR_RES]))
        if P[I_PN_RANGE] > 0.0:
            snr[i] /= noise_floor(r[i], P)
    return r, az, vr, snr, B[:, C_SW].astype(int)


def measured_rcs(det, mt, ego, P, rng):
    """The kernel's reported RCS (``measurement.measure``) of detections (range, azimuth,
    vr, power)."""
    n = det.shape[0]
    D = np.zeros((n, D_COLS))
    D[:, D_R], D[:, D_AZ], D[:, D_VR], D[:, D_POW] = det[:, 0], det[:, 1], det[:, 2], det[:, 3]
    D[:, D_GHOST] = 0.0
    M = np.empty((M_COLS, n))
    measure(D, M, 0, n, np.ascontiguousarray(mt), np.ascontiguousarray(ego), P, rng)
    return M[2].copy()


def run_class(name: str, worlds: int, seed: int, chains, rng, steps: int = 6):
    """The calibration's worlds of ``name`` (``object_scans``' draws) through the wrapper."""
    kind, v0, v1 = CLASSES[name]
    col = Collector(RadarParams(), chains, rng)
    world_mod.simulate_scans = col
    try:
        g = np.random.default_rng(seed)
        for k in range(worlds):
            b = BINS[k % len(BINS)]
            dist = b * g.uniform(0.9, 1.1) + (0.9 * kind.width if b < 4 else 0.5 * kind.width)
            vru = _placed(kind, g.uniform(v0, v1), dist, g)
            w = _bare([vru], seed=int(g.integers(1 << 31)))
            for _ in range(steps):
                col.active = False
                w.step(0.0, 0.0)
                col.active = True
                w.step(0.0, 0.0)
    finally:
        world_mod.simulate_scans = col.real
    return col


class SceneCollector(Collector):
    """The standing scene's scans of one sensor (mount index ``mount``): the kernel's count
    (every detection: targets, ground, ghosts, noise) and the chain's over every scatterer
    of the scan (``_scatter`` for every target the sensor may see, ``ground_scatterers``,
    occlusion by ``hidden`` as in ``cell_returns``); the chain's detections are those whose
    cell holds at least the noise mean of some scatterer's power (no noise false alarms:
    the kernel's Poisson ``n_cells pfa`` is added to the chain's count for comparison)."""

    def __init__(self, params, chains, rng, mount: int) -> None:
        super().__init__(params, chains, rng)
        self.mount = mount
        self.kernel_n: list[int] = []
        self.chain_n: dict = {(c, f): [] for c in chains for f in (False, True)}

    def __call__(self, params, targets, req, rng, *args, **kw):
        scans = self.real(params, targets, req, rng, *args, **kw)
        t0 = time.perf_counter()
        P, mount = params._packed, params._mount
        tc = targets.tables().constants
        n_scans, m_t = req.t.shape[0], len(targets)
        boxes = np.ascontiguousarray(req.box, dtype=float).reshape(n_scans, m_t, 5)
        vel = np.ascontiguousarray(req.vel, dtype=float).reshape(n_scans, m_t, 2)
        arc = np.ascontiguousarray(req.arc, dtype=float)
        ego = np.column_stack([req.ex, req.ey, req.eyaw, req.ev, req.ew]).astype(float)
        cap = scan_bound(P, tc, boxes)
        B = np.empty((cap, N_COLS))
        for s in range(n_scans):
            if int(req.mount[s]) != self.mount:
                continue
            self.kernel_n.append(len(scans[s]))
            sx, sy, syaw, svx, svy = sensor_pose(mount[int(req.mount[s])], ego[s])
            cand = _seen(boxes[s], sx, sy, syaw, P)
            n = _scatter(B, boxes[s], vel[s], arc[s], cand, sx, sy, tc, P, self.rng)
            n = ground_scatterers(B, n, sx, sy, syaw, P, self.rng)
            occ = occluders(boxes[s], tc[:, 7], cand, sx, sy)
            keep = np.ones(n, dtype=bool)
            hs = P[I_SENSOR_H]
            for i in range(n):
                dx, dy = B[i, C_X] - sx, B[i, C_Y] - sy
                keep[i] = not (occ.shape[0] and hidden(
                    sx, sy, hs, B[i, C_X], B[i, C_Y], B[i, C_Z], int(B[i, C_TGT]),
                    math.hypot(dx, dy), math.atan2(dy, dx), boxes[s], occ))
            sc = scatterer_snr(B[:n][keep], sx, sy, syaw, svx, svy, P)
            for c in self.chains:
                for cfar in (False, True):
                    k = 0 if sc is None else c.detect(*sc, self.rng, cfar).shape[0]
                    self.chain_n[(c, cfar)].append(k)
        self.timing += time.perf_counter() - t0
        return scans


def run_scene(lots, steps: int, chains, rng, mount: int = 2):
    """``sim.calibration.scene_world(seed, "standing")`` for the lot seeds ``lots``,
    ``steps`` world steps each (the scene rows' loop), scans of mount index ``mount``."""
    rp = RadarParams()
    col = SceneCollector(rp, chains, rng, mount)
    world_mod.simulate_scans = col
    try:
        for seed in lots:
            w = scene_world(seed, "standing")
            for _ in range(steps):
                w.step(0.0, 0.0)
    finally:
        world_mod.simulate_scans = col.real
    return col


def rows(samples):
    """Per range bin: (detections per scan, mean RCS dBsm, scans)."""
    out = []
    for b in BINS:
        sel = [s for s in samples if _in_bin(s[0], b)]
        n = float(np.mean([s[1] for s in sel])) if sel else float("nan")
        vals = np.concatenate([s[2] for s in sel]) if sel else np.empty(0)
        out.append((n, float(vals.mean()) if vals.size else float("nan"), len(sel)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--classes", nargs="*", default=["car", "large vehicle"])
    ap.add_argument("--map", choices=("sum", "max"), default="sum")
    ap.add_argument("--angle-bins", type=int, default=64)
    ap.add_argument("--vr-res", type=float, nargs="+", default=[0.028, 0.1])
    ap.add_argument("--psf-bins", type=int, default=8)
    ap.add_argument("--walk", action="store_true",
                    help="range migration over the CPI in the chain's PSF")
    ap.add_argument("--scene", type=int, nargs="*", default=None, metavar="LOT",
                    help="also the standing scene of these lot seeds (front-left sensor)")
    ap.add_argument("--scene-steps", type=int, default=20)
    ap.add_argument("--check-only", action="store_true")
    a = ap.parse_args()
    rp = RadarParams()
    P = rp._packed
    chains = [Chain(P, v, a.map, a.angle_bins, a.psf_bins, rp.pfa, 99, a.walk) for v in a.vr_res]
    for c in chains:
        print(f"vr_res {c.vr_res:g}: " + "\n  ".join(check_psf(c)))
    if a.check_only:
        return
    rng = np.random.default_rng(12345 + a.seed)
    for name in a.classes:
        ci = list(COUNT_TARGET).index(name)
        t0 = time.perf_counter()
        col = run_class(name, a.worlds, a.seed + ci, chains, rng)
        cols = [("kernel", rows(col.kernel))]
        for c in chains:
            for cfar, lab in ((False, "a"), (True, "b CA")):
                cols.append((f"{lab} {c.vr_res:g}",
                             rows([s[1:] for s in col.chain[c] if s[0] == cfar])))
        print(f"\n{name}: {a.worlds} worlds, seed {a.seed + ci}, map '{a.map}', "
              f"{a.angle_bins} angle bins, walk {a.walk}; {time.perf_counter() - t0:.0f} s "
              f"(chain {col.timing:.0f} s)")
        print("detections per scan (scans) | mean RCS dBsm")
        print(f"{'bin':>4s} {'target':>12s} " + " ".join(f"{lab:>20s}" for lab, _ in cols))
        for i, b in enumerate(BINS):
            tn = COUNT_TARGET[name][i]
            tr = RCS_TARGET.get(name, (float("nan"),) * 6)[i]
            cells = " ".join(f"{r[i][0]:5.1f} ({r[i][2]:4d}) {r[i][1]:+6.1f}" for _, r in cols)
            print(f"{b:4g} {tn:5.1f} {tr:+6.1f} " + cells)
    if a.scene:
        t0 = time.perf_counter()
        col = run_scene(a.scene, a.scene_steps, chains, rng)
        nfa = rp.n_cells * rp.pfa
        print(f"\nstanding scene, lots {a.scene}, {a.scene_steps} steps, front-left sensor, "
              f"{len(col.kernel_n)} scans; {time.perf_counter() - t0:.0f} s: detections per "
              f"scan, kernel {np.mean(col.kernel_n):.1f} (target 95, band >= 71.2)")
        for (c, cfar), v in col.chain_n.items():
            print(f"  chain {'b CA' if cfar else 'a'} vr_res {c.vr_res:g}: {np.mean(v):.1f} "
                  f"+ {nfa:.1f} noise false alarms (the kernel's n_cells pfa)")


if __name__ == "__main__":
    main()
