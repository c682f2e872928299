"""
Your own controller: a PD and a computed torque beside ARSTC
============================================================

The toolbox is not only the paper's loop. Here you write two controllers of
your own as plain functions, turn them into blocks with
:func:`tceas_ctrl.blocks.user_block`, and put them where ARSTC sits: the same
:func:`tceas_ctrl.closed_loop`, the same road, the same metrics, figures,
Bode plots and margins, the numba engine and the stiff solver with its exact
Jacobian, and one run as the controller would run on hardware (sampled,
through :func:`tceas_ctrl.sampled_loop`).

A controller block reads the command ``xdh xda vdh vda adh ada`` and the
plant's ``qh qa wh wa`` and provides the voltages ``uh ua``: that is its
contract (the user guide's "Your own blocks" lists every role's signals).
"""

# %%
import os

import matplotlib.pyplot as plt

import tceas_ctrl as tc
from tceas_ctrl.blocks import PLANT_STATES, REFERENCE_SIGNALS, user_block
from tceas_ctrl.linear import frozen_point, loop_margins, loop_transfer
from tceas_ctrl.linear.plots import bode_figure
from tceas_ctrl.model.mechanics import dynamics_terms, plant_constants
from tceas_ctrl.plotting import show_figures

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# Two controllers as plain functions
# ----------------------------------
# A block's functions take ``(t, x, u, params, xp)``: time, its states, its
# inputs (in the order you name them), its parameters (a named tuple) and a
# math backend ``xp``. Write the math through ``xp`` (``xp.tanh``,
# ``xp.where``, ...): the same function then runs on floats, on arrays, in
# numba's machine code and on CasADi's symbols (the exact Jacobian).
#
# The PD places both axes' poles at -60 rad/s from the model at rest, and
# adds the voltage that holds the elevating mass. The computed torque
# inverts the plant model (the package's own kernel, ``dynamics_terms``) and
# asks for a critically damped error at 150 rad/s.

# %%
def pd_output(t, x, u, p, xp):
    xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa = u
    return (p.kp_h * (xdh - qh) + p.kd_h * (vdh - wh) + p.hold_h,
            p.kp_a * (xda - qa) + p.kd_a * (vda - wa))


def computed_torque_output(t, x, u, p, xp):
    xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa = u
    M11, M22, K11, C11, C12, C21, C22, G1 = dynamics_terms(qh, wh, wa, p.plant, xp)
    vh = adh + p.wn ** 2 * (xdh - qh) + 2.0 * p.wn * (vdh - wh)
    va = ada + p.wn ** 2 * (xda - qa) + 2.0 * p.wn * (vda - wa)
    return ((M11 * vh + C11 * wh + C12 * wa + G1) / K11,
            (M22 * va + C21 * wh + C22 * wa) / p.plant.K22)


c = plant_constants()
M11, M22, K11, C11, _, _, C22, G1 = dynamics_terms(0.1, 0.0, 0.0, c, tc.backend.SCALAR)
wn = 60.0
pd_gains = {"kp_h": M11 * wn ** 2 / K11, "kd_h": (2 * wn * M11 - C11) / K11,
            "kp_a": M22 * wn ** 2 / c.K22, "kd_a": (2 * wn * M22 - C22) / c.K22,
            "hold_h": G1 / K11}
print({k: round(v, 1) for k, v in pd_gains.items()})

pd = user_block(output=pd_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                outputs=("uh", "ua"), params=pd_gains, role="controller", name="pd")
ct_block = user_block(output=computed_torque_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                      outputs=("uh", "ua"), params={"plant": c, "wn": 150.0},
                      role="controller", name="computed_torque")
print(pd)

# %% [markdown]
# The same loop, three controllers, the class E road
# --------------------------------------------------
# ``closed_loop`` takes your block where it takes ``"ARSTC"``. Your
# controllers read no friction estimates, so their loops have no adaptation;
# the loop adds the tracking errors ``z1h, z1a`` the metrics read.

# %%
road = tc.blocks.road_disturbance("E", seed=0)
controllers = {"ARSTC": "ARSTC", "PD": pd, "computed torque": ct_block}
runs = {}
for label, controller in controllers.items():
    loop = tc.closed_loop(controller, "servo", road)
    runs[label] = tc.simulate(loop, T)
    m = tc.tracking_metrics(runs[label])
    print(f"{label:16s} Me h {m.h.Me:9.3g} mrad, a {m.a.Me:9.3g} mrad   engine "
          f"{runs[label].solver['engine']}, {runs[label].solver['method']}, Jacobian "
          f"{runs[label].solver.get('jacobian')}")

# %%
fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
for label, resp in runs.items():
    for ax, name in zip(axes, ("z1h", "z1a")):
        ax.plot(resp.time, 1e3 * resp.outputs[name], label=label, lw=0.9)
        ax.set_ylabel(f"{name} (mrad)")
axes[0].legend()
axes[-1].set_xlabel("time (s)")
fig.suptitle("Tracking errors on the class E road, servo command")

# %% [markdown]
# Bode and margins of every loop
# ------------------------------
# The linear analysis linearizes the diagram as built, your blocks with the
# rest, and breaks it at the elevation voltage ``uh`` (the azimuth loop stays
# closed). Compare the crossovers: ARSTC's high gains put its own far above
# the PD's, and its delay margin far below (what a digital drive must fit).

# %%
loops = {}
for label, controller in controllers.items():
    point = frozen_point(controller, qh=0.1, qa=0.6, wh=0.1, wa=0.1)
    loops[label] = loop_transfer(point, "uh")
    m = loop_margins(loops[label])
    print(f"{label:16s} crossover {m.gain_crossover:10.1f} rad/s, phase margin "
          f"{m.phase_margin:6.2f} deg, delay margin {1e3 * m.delay_margin:8.3f} ms")
bode_figure(loops, title="Loop transfer at uh", fig=plt.figure(figsize=(7, 6),
                                                                layout="constrained"))

# %% [markdown]
# As it would run on a drive: the PD at 10 kHz
# --------------------------------------------
# On hardware the controller reads the encoder's angles and estimated
# speeds, once per sample, and commands ``uh_cmd, ua_cmd``. The same
# function serves: only the signal names and the timebase change.

# %%
digital = tc.DigitalParams(rate=10_000, encoder_bits=18, speed_estimator="filtered")
pd_digital = user_block(output=pd_output,
                        inputs=REFERENCE_SIGNALS + ("qh_meas", "qa_meas", "wh_est", "wa_est"),
                        outputs=("uh_cmd", "ua_cmd"), params=pd_gains, role="controller",
                        name="pd", dt=digital.Ts)
sampled = tc.simulate_sampled(tc.sampled_loop(pd_digital, "servo", road, digital=digital),
                              min(T, 2.0))
m = tc.tracking_metrics(sampled)
print(f"PD at {digital.rate:g} Hz, 18-bit encoder: Me h {m.h.Me:.3g} mrad, a {m.a.Me:.3g} mrad")

# %% [markdown]
# A campaign with your controller
# -------------------------------
# Put the functions in a module of yours (``mypkg/ctrl.py``) with a function
# that returns the block, ``def make_pd(): return user_block(...)``, and
# name it in the campaign spec beside the paper's:
# ``"controllers": ["ARSTC", "mypkg.ctrl:make_pd"]``. A function that takes
# ``controller_model`` gets each draw's model error.
#
# Exercises
# ---------
# 1. Raise the PD's ``wn`` to 200 rad/s: how do Me, the crossover and the
#    phase margin move, and what does the sampled run at 10 kHz say?
# 2. Give the computed torque a model with 10 % more elevating mass
#    (``plant_constants(tc.PlantParams().replace(mh=...))``) and compare it
#    with ARSTC, which adapts to friction but not to mass.
# 3. Add integral action: a state per axis, ``update`` returning the angle
#    errors, and ``states=("ih", "ia")`` in ``user_block``.

show_figures()      # on a display; PNG files without one
