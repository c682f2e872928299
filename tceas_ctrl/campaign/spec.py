"""The campaign specification: what is uncertain, how it is drawn, what is run.

A spec is a JSON or TOML file (or a dict) with these keys, every one
optional (the defaults are :data:`DEFAULT_SPEC`):

``draws`` (int >= 1), ``seed`` (int >= 0), ``controllers`` (a list of
'ARSTC', 'ARSC', 'ARC' and your own as ``"module:function"``, a function
that returns the controller block: see :mod:`tceas_ctrl.controllers`), ``reference`` ('positioning' or 'servo'), ``T`` and
``dt`` (s), ``implementation`` ('continuous' or 'digital'), ``digital`` (the
fields of :class:`~tceas_ctrl.DigitalParams`, for the digital
implementation), ``gain_scale`` (a number, or 'design' for the design rule
of :func:`tceas_ctrl.digital.design_gain_scale`), and ``uncertain``: a table
of quantity -> distribution.

Quantities:

* ``plant.<field>``: relative error of the true plant's
  :class:`~tceas_ctrl.PlantParams` field against the paper's value
  (``true = nominal (1 + e)``);
* ``model.<field>``: relative error of the controller's model against the
  true plant (``model = true (1 + e)``);
* ``friction.h.<field>``, ``friction.a.<field>``: relative error of a true
  friction parameter (the controller keeps the nominal shape rates);
* ``road.class`` (ISO 8608 letter), ``road.speed`` (km/h), ``road.seed`` (int).

Distributions: ``{dist = "uniform", low, high}``, ``{dist = "normal", std}``
(mean 0, or ``mean``), ``{dist = "choice", values = [...]}``,
``{dist = "integers", low, high}`` (high excluded), ``{dist = "fixed", value}``.
"""

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from .._validation import MAX_GRID_POINTS
from ..controllers import controller_factory, is_user_controller
from ..params import DigitalParams, PlantParams

__all__ = ["CampaignSpec", "Distribution", "DEFAULT_SPEC", "load_spec", "SpecError", "MAX_RUNS",
           "MIN_T"]

#: The documented default campaign: 200 paired draws on the servo command.
DEFAULT_SPEC = {
    "draws": 200,
    "seed": 0,
    "controllers": ["ARSTC", "ARSC", "ARC"],
    "reference": "servo",
    "T": 10.0,
    "dt": 1e-3,
    "implementation": "continuous",
    "digital": {},
    "gain_scale": 1.0,
    "uncertain": {
        "plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1},
        "plant.ma": {"dist": "uniform", "low": -0.1, "high": 0.1},
        "model.mh": {"dist": "normal", "std": 0.05},
        "model.ma": {"dist": "normal", "std": 0.05},
        "friction.h.fs1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "friction.h.fc1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "friction.a.fs1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "friction.a.fc1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "road.class": {"dist": "choice", "values": ["D", "E", "F"]},
        "road.speed": {"dist": "uniform", "low": 20.0, "high": 40.0},
        "road.seed": {"dist": "integers", "low": 0, "high": 1000000},
    },
}

_CONTROLLERS = ("ARSTC", "ARSC", "ARC")
#: Most runs (draws x controllers) one campaign may hold: its task list and runs.csv are
#: built whole, so a mistyped number of draws is refused before any work.
MAX_RUNS = 1_000_000
#: Shortest horizon of a run, s: 100 points of the 1 ms grid, as ``reproduce`` asks.
MIN_T = 0.1
_PLANT_FIELDS = tuple(f.name for f in dataclasses.fields(PlantParams))
_FRICTION_FIELDS = ("fs1", "fs2", "fs3", "fc1", "fc2", "fb1")
#: The arguments of each distribution (``mean`` of ``normal`` is optional).
_ARGS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "choice": ("values",),
         "integers": ("low", "high"), "fixed": ("value",)}


class SpecError(ValueError):
    """A campaign spec with a field that is not allowed; the message names it."""


def _number(where, value, low=None, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (
            integer and not float(value).is_integer()) or not math.isfinite(value):
        kind = "a whole number" if integer else "a finite number"
        raise SpecError(f"{where} = {value!r} is not allowed: must be {kind}")
    if low is not None and value < low:
        raise SpecError(f"{where} = {value!r} is not allowed: must be >= {low}")
    return int(value) if integer else float(value)


@dataclass(frozen=True)
class Distribution:
    """One uncertain quantity's distribution (see the module docstring)."""

    dist: str
    args: tuple

    @classmethod
    def parse(cls, where, data):
        if not isinstance(data, dict) or "dist" not in data:
            raise SpecError(f"{where} = {data!r} is not allowed: must be a table with 'dist' "
                            "('uniform', 'normal', 'choice', 'integers' or 'fixed')")
        kind = data["dist"]
        if kind not in _ARGS:
            raise SpecError(f"{where}.dist = {kind!r} is not allowed: must be one of "
                            + ", ".join(map(repr, _ARGS)))
        allowed = set(_ARGS[kind]) | {"dist"}
        unknown = sorted(set(data) - allowed)
        missing = [k for k in _ARGS[kind] if k not in data and k != "mean"]
        if unknown or missing:
            raise SpecError(f"{where}: {kind} takes {sorted(allowed - {'dist'})}; unknown "
                            f"{unknown}, missing {missing}")
        if kind in ("uniform", "integers"):      # integers: high excluded
            whole = kind == "integers"
            low, high = (_number(f"{where}.{k}", data[k], integer=whole) for k in ("low", "high"))
            if high < low or (whole and high == low):
                raise SpecError(f"{where}: high = {high!r} is not allowed: must be "
                                f"{'>' if whole else '>='} low")
            if whole and not -2**63 <= low < high <= 2**63 - 1:
                raise SpecError(f"{where}: low = {low!r}, high = {high!r} are not allowed: "
                                "must be 64-bit integers (between -2**63 and 2**63 - 1)")
            if not whole and not math.isfinite(high - low):
                raise SpecError(f"{where}: low = {low!r}, high = {high!r} are not allowed: "
                                "high - low must be a finite number")
            return cls(kind, (low, high))
        if kind == "normal":
            return cls(kind, (_number(f"{where}.mean", data.get("mean", 0.0)),
                              _number(f"{where}.std", data["std"], low=0.0)))
        if kind == "choice":
            values = data["values"]
            if not isinstance(values, list) or not values:
                raise SpecError(f"{where}.values = {values!r} is not allowed: must be a "
                                "non-empty list")
            return cls(kind, tuple(values))
        return cls(kind, (data["value"],))

    def sample(self, rng):
        """One value, from the generator `rng`."""
        if self.dist == "uniform":
            return float(rng.uniform(*self.args))
        if self.dist == "normal":
            return float(rng.normal(*self.args))
        if self.dist == "integers":
            return int(rng.integers(*self.args))
        if self.dist == "choice":
            return self.args[int(rng.integers(len(self.args)))]
        return self.args[0]

    def to_dict(self):
        values = (list(self.args),) if self.dist == "choice" else self.args
        return {"dist": self.dist, **dict(zip(_ARGS[self.dist], values))}


def _values_of(dist):
    """The values a choice or fixed distribution can draw (None for the others)."""
    return dist.args if dist.dist == "choice" else dist.args[:1] if dist.dist == "fixed" \
        else None


def _numeric(name, dist, integer=False, low=None):
    """`dist`, if every value it can draw is a finite number (an integer if `integer`),
    and at least `low` where given."""
    values = _values_of(dist)
    kind = "integers" if integer else "finite numbers"
    if integer and dist.dist not in ("integers", "choice", "fixed"):
        raise SpecError(f"uncertain.{name}: must draw integers ('integers', or a choice or "
                        f"fixed of integers); got {dist.to_dict()}")
    if values is not None and not all(
            isinstance(v, int if integer else (int, float)) and not isinstance(v, bool)
            and math.isfinite(v) for v in values):
        raise SpecError(f"uncertain.{name}: must draw {kind}; got {dist.to_dict()}")
    least = values if values is not None else dist.args[:1] if dist.dist == "integers" \
        else ()
    if low is not None and any(v < low for v in least):
        raise SpecError(f"uncertain.{name}: must draw values >= {low}; got {dist.to_dict()}")
    return dist


def _check_quantity(name, dist):
    """`dist`, if `name` is a known quantity it may describe, drawing values of its kind."""
    parts = name.split(".")
    if parts[0] in ("plant", "model") and len(parts) == 2 and parts[1] in _PLANT_FIELDS:
        return _numeric(name, dist)
    if parts[0] == "friction" and len(parts) == 3 and parts[1] in ("h", "a") and (
            parts[2] in _FRICTION_FIELDS):
        return _numeric(name, dist)
    if name == "road.class":
        bad = [v for v in (dist.args if dist.dist == "choice" else dist.args[:1])
               if v not in tuple("ABCDEFGH")]
        if dist.dist not in ("choice", "fixed") or bad:
            raise SpecError(f"uncertain.{name}: must be a choice (or fixed) of ISO 8608 "
                            f"classes 'A' ... 'H'; got {dist.to_dict()}")
        return dist
    if name == "road.speed":
        return _numeric(name, dist)
    if name == "road.seed":
        return _numeric(name, dist, integer=True, low=0)
    raise SpecError(f"uncertain.{name} is not a known quantity: use plant.<field>, "
                    "model.<field> (fields of PlantParams), friction.h.<field> or "
                    f"friction.a.<field> (one of {list(_FRICTION_FIELDS)}), road.class, "
                    "road.speed or road.seed")


@dataclass(frozen=True)
class CampaignSpec:
    """A checked campaign spec (build it with :meth:`from_dict` or :func:`load_spec`)."""

    draws: int
    seed: int
    controllers: tuple
    reference: str
    T: float
    dt: float
    implementation: str
    digital: dict
    gain_scale: object
    uncertain: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, data, **overrides):
        """Check `data` (missing keys take :data:`DEFAULT_SPEC`'s values); `overrides` win."""
        if not isinstance(data, dict):
            raise SpecError(f"the spec must be a table (a dict), got {type(data).__name__}")
        unknown = sorted(set(data) - set(DEFAULT_SPEC))
        if unknown:
            raise SpecError(f"unknown key(s) {unknown}; allowed: {sorted(DEFAULT_SPEC)}")
        if any(v is not None for v in overrides.values()):
            cls.from_dict(data)       # the spec's own values too: an option hides no bad one
        merged = {**DEFAULT_SPEC, **data, **{k: v for k, v in overrides.items()
                                             if v is not None}}
        draws = _number("draws", merged["draws"], low=1, integer=True)
        runs = draws * len(merged["controllers"]) if isinstance(merged["controllers"],
                                                                list) else draws
        if runs > MAX_RUNS:
            raise SpecError(f"draws = {draws!r} gives {runs} runs, above the {MAX_RUNS} one "
                            "campaign may hold: split it into campaigns of other seeds")
        seed = _number("seed", merged["seed"], low=0, integer=True)
        controllers = merged["controllers"]
        if (not isinstance(controllers, list) or not controllers
                or any(not isinstance(c, str) or (c not in _CONTROLLERS
                                                  and not is_user_controller(c))
                       for c in controllers)
                or len(set(controllers)) != len(controllers)):
            raise SpecError(f"controllers = {controllers!r} is not allowed: must be a list of "
                            "distinct names among 'ARSTC', 'ARSC', 'ARC' and "
                            "'module:function' (a function that returns a controller block)")
        for name in controllers:
            if is_user_controller(name):
                try:                     # found now, not in every run
                    controller_factory(name)
                except ValueError as error:
                    raise SpecError(str(error)) from None
        if merged["reference"] not in ("positioning", "servo"):
            raise SpecError(f"reference = {merged['reference']!r} is not allowed: must be "
                            "'positioning' or 'servo'")
        T, dt = _number("T", merged["T"]), _number("dt", merged["dt"])
        if not T > 0 or not dt > 0 or abs(T / dt - round(T / dt)) > 1e-9 * T / dt:
            raise SpecError(f"T = {T!r}, dt = {dt!r} are not allowed: both > 0 and T a whole "
                            "multiple of dt")
        if T < MIN_T:
            raise SpecError(f"T = {T!r} is not allowed: must be >= {MIN_T:g} s (the metrics "
                            "need at least 100 points of the 1 ms grid)")
        if merged["implementation"] not in ("continuous", "digital"):
            raise SpecError(f"implementation = {merged['implementation']!r} is not allowed: "
                            "must be 'continuous' or 'digital'")
        digital = merged["digital"]
        if not isinstance(digital, dict):
            raise SpecError(f"digital = {digital!r} is not allowed: must be a table of "
                            "DigitalParams fields")
        try:
            digital_params = DigitalParams.from_dict(digital)
        except (TypeError, ValueError) as exc:
            raise SpecError(f"digital: {exc}") from None
        # what simulate and simulate_sampled would refuse in every run: refuse it here
        points = round(T / dt) + 1
        if points > MAX_GRID_POINTS:
            raise SpecError(f"T = {T!r}, dt = {dt!r} give {points} grid points per run, above "
                            f"the {MAX_GRID_POINTS} allowed: use a larger dt or a shorter T")
        samples = math.ceil(T * digital_params.rate - 1e-9)
        if merged["implementation"] == "digital" and samples > MAX_GRID_POINTS:
            raise SpecError(f"T = {T!r} at {digital_params.rate:g} Hz gives {samples} samples "
                            f"per run, above the {MAX_GRID_POINTS} allowed: use a shorter T")
        if merged["implementation"] == "digital" and 1.0 / digital_params.rate > T:
            raise SpecError(f"digital.rate = {digital_params.rate:g} Hz is not allowed with "
                            f"T = {T!r}: its sample time {1.0 / digital_params.rate:g} s is "
                            "longer than the run; raise the rate or T")
        continuous = merged["implementation"] == "continuous"
        if continuous and digital:
            raise SpecError(f"digital = {digital!r} is given but implementation = "
                            "'continuous': the table would be ignored; set implementation = "
                            "'digital', or leave the table out")
        scale = merged["gain_scale"]
        if scale == "design" and continuous:
            raise SpecError("gain_scale = 'design' is not allowed with implementation = "
                            "'continuous': the design rule is the digital implementation's; "
                            "give a number")
        if scale != "design":
            scale = _number("gain_scale", scale)
            if scale <= 0:
                raise SpecError(f"gain_scale = {scale!r} is not allowed: must be > 0 or "
                                "'design'")
        uncertain = merged["uncertain"]
        if not isinstance(uncertain, dict):
            raise SpecError(f"uncertain = {uncertain!r} is not allowed: must be a table of "
                            "quantity -> distribution")
        parsed = {name: _check_quantity(name, Distribution.parse(f"uncertain.{name}",
                                                                 uncertain[name]))
                  for name in sorted(uncertain)}
        return cls(draws, seed, tuple(controllers), merged["reference"], T, dt,
                   merged["implementation"], dict(digital), scale, parsed)

    def to_dict(self):
        """The spec as plain data (what ``spec.json`` in the output directory holds)."""
        return {"draws": self.draws, "seed": self.seed, "controllers": list(self.controllers),
                "reference": self.reference, "T": self.T, "dt": self.dt,
                "implementation": self.implementation, "digital": dict(self.digital),
                "gain_scale": self.gain_scale,
                "uncertain": {k: d.to_dict() for k, d in self.uncertain.items()}}

    @property
    def quantities(self):
        """Names of the uncertain quantities, sorted (the column order of ``runs.csv``)."""
        return tuple(self.uncertain)


def load_spec(path=None, **overrides):
    """Read a spec file (``.json`` or ``.toml``); the default spec if `path` is None.

    Raises
    ------
    SpecError
        For a missing or unreadable file, or a field that is not allowed.
    """
    if path is None:
        return CampaignSpec.from_dict({}, **overrides)
    path = Path(path)
    if path.is_dir():
        raise SpecError(f"spec file {str(path)!r} is a directory: give a .json or .toml file")
    if not path.is_file():
        raise SpecError(f"spec file {str(path)!r} does not exist")
    if path.suffix not in (".json", ".toml"):
        raise SpecError(f"spec file {str(path)!r} is not allowed: must end in .json or .toml")
    kind = "TOML" if path.suffix == ".toml" else "JSON"
    if path.suffix == ".toml":
        try:
            import tomllib
        except ImportError:                # Python 3.10
            raise SpecError(f"spec file {str(path)!r}: reading TOML needs Python 3.11 or "
                            "later (tomllib); give the spec as .json") from None
    try:
        text = path.read_text()
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        raise SpecError(f"spec file {str(path)!r} is not valid {kind}: {exc}") from None
    return CampaignSpec.from_dict(data, **overrides)
