"""
Solutions: 06 road disturbance
==============================

Worked solutions of the three exercises at the end of example 06 (the ISO 8608
road, the hull's motion and the disturbance torques on the axes).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
from scipy.signal import welch

import tceas_ctrl as tc
from tceas_ctrl.model.vehicle import VehicleParams
from tceas_ctrl.signals import RoadProfile, iso8608_psd

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0
print(f"horizon T = {T:g} s")

# %% [markdown]
# Exercise 1
# ----------
# Make the profile of classes ``"D"`` and ``"F"`` with ``RoadProfile``: by what
# factor does the RMS change from one class to the next, and does
# ``iso8608_psd`` explain it?
#
# ``road.rms`` is the RMS of the harmonics over an infinite distance; we also
# print the standard deviation of the left track over the 200 m of example 06,
# a finite sample.

# %%
x = np.arange(0.0, 200.0, 0.05)
rms, sample, gd0 = {}, {}, {}
for road_class in "DEF":
    road = RoadProfile(road_class, seed=0)
    rms[road_class] = road.rms
    sample[road_class] = np.std(road.height(x)[0])
    gd0[road_class] = float(iso8608_psd(0.1, road_class))
    print(f"class {road_class}: RMS {1e3 * rms[road_class]:.2f} mm (200 m sample "
          f"{1e3 * sample[road_class]:.2f} mm), Gd(0.1) {gd0[road_class]:.4g} m^3")
for lo, hi in ("DE", "EF"):
    print(f"{lo} -> {hi}: RMS x {rms[hi] / rms[lo]:.4f}, 200 m sample x "
          f"{sample[hi] / sample[lo]:.4f}, Gd x {gd0[hi] / gd0[lo]:.4f}, "
          f"sqrt(Gd ratio) {np.sqrt(gd0[hi] / gd0[lo]):.4f}")
n = np.geomspace(0.011, 2.83, 5)
print("Gd(F) / Gd(E) at", np.round(n, 3), "cycles/m:",
      np.round(iso8608_psd(n, "F") / iso8608_psd(n, "E"), 6))

# %% [markdown]
# How to read it: ``iso8608_psd`` is ``Gd(n0) (n / n0)^-2`` with the same
# slope for every class, so the ratio of two classes' PSDs is the same at
# every ``n`` (the last line) and equals the ratio of their ``Gd(n0)``. The
# variance is the PSD's integral over the band, so it scales by that ratio,
# and the RMS by its square root: compare the "RMS x" column with
# "sqrt(Gd ratio)". With the same seed the phases and frequencies are the same
# for every class and only the amplitudes scale, so the 200 m sample scales by
# the same factor, whatever its own size against the infinite-distance RMS
# (a 200 m stretch holds only a few periods of the longest wavelengths).

# %% [markdown]
# Exercise 2
# ----------
# Halve the speed: ``tc.blocks.road_disturbance(seed=0,
# vehicle_params=VehicleParams(speed=15 / 3.6))``. Which of ``dh`` and ``da``
# falls more, and does the vertical error follow?

# At half the speed a run of ``T`` seconds covers half the road, so two
# comparisons: both speeds over ``T`` (the exercise as written, different
# stretches of road), and 15 km/h over ``2 T``, the same stretch as 30 km/h
# over ``T``. RMS here is the standard deviation over the run.

# %%
SIGNALS = ("dh", "da", "z1h", "z1a", "hull_z_acc", "hull_pitch_acc", "hull_roll_acc",
           "hull_pitch", "hull_roll")
runs = {}
for kmh, horizon in ((30.0, T), (15.0, T), (15.0, 2 * T)):
    disturbance = tc.blocks.road_disturbance(seed=0, vehicle_params=VehicleParams(speed=kmh / 3.6))
    runs[kmh, horizon] = tc.simulate(tc.closed_loop("ARSTC", "positioning", disturbance),
                                     T=horizon)
    print(f"{kmh:g} km/h over {horizon:g} s ({kmh / 3.6 * horizon:.3g} m of road):")
    print(tc.tracking_metrics(runs[kmh, horizon]))

fast = runs[30.0, T]
print(f"sqrt(15 / 30) = {np.sqrt(15.0 / 30.0):.3f}")
for label, slow in (("same time", runs[15.0, T]), ("same road", runs[15.0, 2 * T])):
    print(f"15 km/h / 30 km/h, {label}:")
    ratio = {}
    for name in SIGNALS:
        ratio[name] = float(np.std(slow.outputs[name]) / np.std(fast.outputs[name]))
        peak = float(np.max(np.abs(slow.outputs[name])) / np.max(np.abs(fast.outputs[name])))
        print(f"  {name:15s} RMS x {ratio[name]:.3f}, peak x {peak:.3f}")
    falls_more = "dh" if ratio["dh"] < ratio["da"] else "da"
    print(f"  falls more (RMS): {falls_more}; the two RMS ratios differ by "
          f"{abs(ratio['dh'] / ratio['da'] - 1):.1%}")
    close = abs(ratio["z1h"] / ratio["dh"] - 1.0) < 0.1
    print(f"  vertical error RMS x {ratio['z1h']:.3f} vs dh RMS x {ratio['dh']:.3f}: "
          f"{'within' if close else 'not within'} 10 % of each other")

# %% [markdown]
# How to read it: a road harmonic of spatial frequency ``n`` reaches the
# wheels at ``f = v n``, so halving the speed halves every frequency the hull
# sees. With the ISO slope ``n^-2`` the road's PSD in time is
# ``Gd(f / v) / v``, proportional to ``v / f^2``: the same shape at both
# speeds, with the power scaled by ``v``. A linear vehicle would then have all
# its signals scaled by ``sqrt(15 / 30)`` (printed), were it not for two
# things that depend on the speed: the band shifts (the road's shortest
# wavelengths now reach only half the frequency, the longest reach lower),
# and the wheelbase filter (the rear wheels see the front's road later, which
# shapes pitch and roll). The printed hull ratios show how far each signal
# departs from the baseline. ``dh`` is made of the hull's accelerations
# (heave, pitch and roll acceleration acting on the unbalanced elevating mass
# and its inertia), ``da`` of its tilts (the unbalance
# ``mh Rc g (pitch sin qa + roll cos qa)``) and its angular accelerations:
# whichever falls more is the one whose dominant hull signals fall more, and
# the verdict lines say which. If the two ratios differ by a few percent
# only, the answer is "about equally", and it can flip with the stretch of
# road (compare the two comparisons, and a short run against a 10 s one). The
# vertical error is quasi-static, ``z1h ~ -dh / (M11 k1 (k2 + k2s))``
# (solutions of example 04, exercise 3), so its ratio should follow ``dh``'s;
# the last line of each comparison checks it.

# %% [markdown]
# Exercise 3
# ----------
# Use ``n_bins=50`` and ``n_bins=400`` in ``RoadProfile``: how closely does the
# Welch estimate follow the ISO line in each case?
#
# The same Welch estimate as in example 06 (20 km, ``nperseg = 2**15``), for
# 50, 200 (the default) and 400 harmonics. Two measures: point by point, the
# share of Welch frequencies within 3 dB of the ISO line; and band by band, the
# estimate's mean over each of eight logarithmic bands of the 0.011-2.83
# cycles/m range against the ISO line's mean there, in dB.

# %%
long_x = np.arange(0.0, 20000.0, 0.1)
edges = np.geomspace(0.011, 2.83, 9)
spectra = {}
for n_bins in (50, 200, 400):
    road = RoadProfile("E", seed=0, n_bins=n_bins)
    n, psd = welch(road.height(long_x)[0], fs=10.0, nperseg=2**15)
    band = (n > 0.011) & (n < 2.83)
    spectra[n_bins] = (n[band], psd[band])
    iso = iso8608_psd(n[band], "E")
    within = np.mean(np.abs(10 * np.log10(psd[band] / iso)) < 3.0)
    band_db = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (n[band] >= lo) & (n[band] < hi)
        band_db.append(10 * np.log10(np.mean(psd[band][inside]) / np.mean(iso[inside])))
    variance = np.trapezoid(psd[band], n[band]) / np.trapezoid(iso, n[band])
    resolution = n[1] - n[0]
    top_bin = road.n_high * (1.0 - (road.n_low / road.n_high) ** (1.0 / n_bins))
    print(f"n_bins {n_bins}: {100 * within:.1f} % of the Welch points within 3 dB; band means "
          f"vs ISO (dB): {np.round(band_db, 2)}; largest |dB| {np.max(np.abs(band_db)):.2f}; "
          f"variance / ISO line's, on the same grid, {variance:.3f}")
    print(f"  Welch resolution {resolution:.3g} cycles/m, width of the top bin {top_bin:.3g} "
          f"cycles/m; {n_bins / 8:g} bins per band")

fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True, layout="constrained")
for ax, (n_bins, (nb, psd)) in zip(axes, spectra.items()):
    ax.loglog(nb, psd, lw=0.5, label="Welch estimate (20 km)")
    ax.loglog(nb, iso8608_psd(nb, "E"), "k--", label="ISO 8608 class E")
    ax.set(xlabel="spatial frequency (cycles/m)", title=f"n_bins = {n_bins}")
axes[0].set_ylabel("Gd (m^3)")
axes[0].legend()

# %% [markdown]
# How to read it: the profile is a sum of ``n_bins`` cosines, so its spectrum
# is a comb of lines, one per harmonic. When the Welch resolution is much finer
# than the spacing of the harmonics (printed), the estimate is a line at each
# harmonic and a leakage floor in between: point by point it follows the ISO
# line only where it crosses it, which is what the "within 3 dB" share
# measures. More harmonics make the comb denser, so that share should grow
# with ``n_bins``. Averaged over a band, each harmonic carries exactly the ISO
# integral of its bin, so the band means should sit near 0 dB and the
# variance ratio near 1, up to the window's leakage. Where the number of bins
# per band is not whole (printed), some bins straddle a band edge and put all
# their power on one side of it, which shows as the larger band deviations of
# the coarser profiles. In short: a harmonic profile follows the ISO line on
# average over bands, not point by point; how closely it does band by band is
# what the printed dB values say for each ``n_bins``.

# %%
plt.show()
