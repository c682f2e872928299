"""Controllers of a user's own, in a module of their own (as a reader's would be).

Imported by the tests, and named ``"user_controllers:make_pd"`` in campaign
specs (the tests' directory is on ``sys.path``).
"""

import tceas_ctrl as tc
from tceas_ctrl.blocks import PLANT_STATES, REFERENCE_SIGNALS, user_block
from tceas_ctrl.model.mechanics import dynamics_terms, plant_constants


def _placed_pd(wn=60.0):
    """PD gains that place both axes' poles at ``-wn`` (double), from the model at rest."""
    M11, M22, K11, C11, _, _, C22, G1 = dynamics_terms(0.1, 0.0, 0.0, plant_constants(),
                                                       tc.backend.SCALAR)
    K22 = plant_constants().K22
    return {"kp_h": M11 * wn ** 2 / K11, "kd_h": (2 * wn * M11 - C11) / K11,
            "kp_a": M22 * wn ** 2 / K22, "kd_a": (2 * wn * M22 - C22) / K22,
            "g_over_k": G1 / K11}


#: A PD with gravity compensation, both axes' poles at -60 rad/s.
PD = _placed_pd()


def pd_output(t, x, u, p, xp):
    xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa = u
    return (p.kp_h * (xdh - qh) + p.kd_h * (vdh - wh) + p.g_over_k,
            p.kp_a * (xda - qa) + p.kd_a * (vda - wa))


def computed_torque_output(t, x, u, p, xp):
    """Inverse dynamics on the package's own model kernel, with a PD outer loop."""
    xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa = u
    M11, M22, K11, C11, C12, C21, C22, G1 = dynamics_terms(qh, wh, wa, p.plant, xp)
    vh = adh + p.wn ** 2 * (xdh - qh) + 2.0 * p.wn * (vdh - wh)
    va = ada + p.wn ** 2 * (xda - qa) + 2.0 * p.wn * (vda - wa)
    return ((M11 * vh + C11 * wh + C12 * wa + G1) / K11,
            (M22 * va + C21 * wh + C22 * wa) / p.plant.K22, qh - xdh, qa - xda)


def make_pd(digital=None):
    """The PD block; with `digital`, the same law at its samples (dt = digital.Ts)."""
    if digital is None:
        return user_block(output=pd_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                          outputs=("uh", "ua"), params=PD, role="controller", name="pd")
    return user_block(output=pd_output,
                      inputs=REFERENCE_SIGNALS + ("qh_meas", "qa_meas", "wh_est", "wa_est"),
                      outputs=("uh_cmd", "ua_cmd"), params=PD, role="controller", name="pd",
                      dt=digital.Ts)


def make_computed_torque(controller_model=None, wn=150.0):
    """The computed-torque block, on `controller_model` (the paper's plant if None)."""
    return user_block(output=computed_torque_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                      outputs=("uh", "ua", "z1h", "z1a"),
                      params={"plant": plant_constants(controller_model), "wn": wn},
                      role="controller", name="computed_torque")
