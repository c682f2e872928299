"""What the paper reports: its tables 1-4 and the list of its figures 4-15.

Values from Yuan et al., Actuators 2025, 14(8), 396, section 4, in mrad.
Table 3's printed caption says "positioning"; its place in section 4.2 and
its values show it is the servo run (the vertical axis), as table 4 is.
"""

__all__ = ["PAPER_HORIZON", "PAPER_TABLES", "TABLE_RUNS", "FIGURES", "CONTROLLERS", "REFERENCES",
           "AXES"]

CONTROLLERS = ("ARSTC", "ARSC", "ARC")
#: Length of the paper's runs, s (section 4).
PAPER_HORIZON = 10.0
REFERENCES = ("positioning", "servo")
AXES = {"h": "vertical", "a": "horizontal"}

#: Table number -> (reference, axis).
TABLE_RUNS = {1: ("positioning", "h"), 2: ("positioning", "a"), 3: ("servo", "h"),
              4: ("servo", "a")}

#: Table number -> controller -> (Me, Ae, Se) in mrad, as printed.
PAPER_TABLES = {
    1: {"ARSTC": (0.4892, 0.06481, 0.07844), "ARSC": (0.5490, 0.09726, 0.1171),
        "ARC": (0.7249, 0.1449, 0.1198)},
    2: {"ARSTC": (0.4952, 0.1020, 0.1100), "ARSC": (0.7288, 0.1284, 0.1504),
        "ARC": (0.7615, 0.1400, 0.1126)},
    3: {"ARSTC": (0.5574, 0.1450, 0.1822), "ARSC": (0.9365, 0.1674, 0.2107),
        "ARC": (1.2018, 0.1973, 0.1552)},
    4: {"ARSTC": (3.7124, 0.5482, 0.9239), "ARSC": (3.8467, 0.5651, 0.9284),
        "ARC": (4.2372, 0.6573, 0.9196)},
}

#: Figure number -> (kind, reference, axis or None, caption of the paper).
FIGURES = {
    4: ("tracking", "positioning", "h", "Angle tracking of vertical subsystem"),
    5: ("tracking", "positioning", "a", "Angle tracking of horizontal subsystem"),
    6: ("errors", "positioning", "h", "Positioning angle tracking errors of vertical subsystem"),
    7: ("errors", "positioning", "a",
        "Positioning angle tracking errors of horizontal subsystem"),
    8: ("estimates", "positioning", "h", "Parameter estimation of vertical subsystem"),
    9: ("estimates", "positioning", "a", "Parameter estimation of horizontal subsystem"),
    10: ("inputs", "positioning", None,
         "Control inputs of positioning angle tracking of vertical and horizontal subsystems"),
    11: ("tracking", "servo", "h", "Servo angle tracking of vertical subsystem"),
    12: ("tracking", "servo", "a", "Servo angle tracking of horizontal subsystem"),
    13: ("errors", "servo", "h", "Servo angle tracking errors of vertical subsystem"),
    14: ("errors", "servo", "a", "Servo angle tracking errors of horizontal subsystem"),
    15: ("inputs", "servo", None,
         "Control inputs of servo angle tracking of vertical and horizontal subsystems"),
}
