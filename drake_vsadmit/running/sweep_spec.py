"""A sweep's spec and plan: the YAML spec of ``vsadmit sweep`` parsed and checked, and every run it stands for
built and validated before anything runs (:mod:`drake_vsadmit.running.sweep` runs the plan).

The spec (every key but ``case`` and ``controllers`` optional)::

    case: 1                          # a case number or case file, as `vsadmit run --case`
    controllers: [ltasmc, asmc]      # names of drake_vsadmit.config.CONTROLLERS
    duration_s: 5.0                  # simulated time of every run (default: the case's)
    seeds: 3                         # a count (seeds 0, 1, 2) or a list of distinct seeds, e.g. [0, 7]
    grid:                            # full factorial over these fields (dotted configuration fields)
      admittance.rho: [100, 200, 400]
      admittance.k_j: [0.04, 0.08]
    zip:                             # fields that vary together: one more axis (lists of one length)
      saturation.tau_max_Nm: [[8, 8, 8, 8, 8, 8], [12, 12, 12, 12, 12, 12]]
      saturation.tau_min_Nm: [[-8, -8, -8, -8, -8, -8], [-12, -12, -12, -12, -12, -12]]
    random:                          # each field: one distribution and its number of draws (default 1)
      surface.stiffness_N_per_m: {loguniform: [5.0e3, 2.0e4], samples: 3}
      trajectory.force_N: {uniform: [8, 12], samples: 2}
      control.inertia_uncertainty: {normal: [0.0, 0.02]}
      asmc.law: {choice: [integral, static], samples: 2}
    random_seed: 0                   # seeds the draws of `random` (default 0)
    set:                             # fixed changes of every run
      camera.pixel_noise_std_px: 0.025

Runs: every combination of the grid values, the zip points and the random draws (each random field is one more
axis of its ``samples`` draws, crossed with the grid and the other random fields), for every controller and seed.  The
draws are made once, before any run, and shared by all controllers and seeds.  Seed rule: field F's draws come,
one after the other, from ``numpy.random.default_rng(SeedSequence([random_seed, int(sha256(F)[:8], 16)]))``,
so they depend only on ``random_seed``, F and the distribution: adding, removing or reordering other fields
does not change them, and asking for more samples keeps the first ones.  ``choice`` picks with replacement
(identical configurations then run once).

Every run's configuration is built (``config.replace``, the path of ``vsadmit run --set``) and validated
before the first run starts, so a typo anywhere is refused with one line and nothing is run or written.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_vsadmit.config import Config, ConfigError, dump_config, replace, resolve_config
from drake_vsadmit.config import schema as yaml_schema

#: Hex digits of sha256(config.yaml) that name a run (64 bits).
RUN_ID_LENGTH = 16

#: Keys of a spec: required, then optional.
REQUIRED_KEYS = ("case", "controllers")
OPTIONAL_KEYS = ("duration_s", "seeds", "grid", "zip", "random", "random_seed", "set")
SPEC_KEYS = REQUIRED_KEYS + OPTIONAL_KEYS
#: Distributions of ``random:`` and what their parameters are.
DISTRIBUTIONS = {
    "uniform": "[low, high] with low < high",
    "normal": "[mean, standard deviation] with standard deviation > 0",
    "loguniform": "[low, high] with 0 < low < high",
    "choice": "a non-empty list of values",
}
#: Configuration fields a spec sets through its own keys, not through grid, random or set.
OWN_KEYS = {"controller": "controllers", "seed": "seeds"}
#: The most runs a plan may hold: each is a configuration built and validated up front (about 5 kB of YAML and a
#: Config) and a simulation of seconds to minutes, so 10**5 is hundreds of MB and weeks of computing.
MAX_PLAN_RUNS = 10**5


class SpecError(ConfigError):
    """The sweep spec is invalid; the message is one line naming the key, the value and what is allowed."""


# ----------------------------------------------------------------------------------------------------------
# The spec


@dataclass(frozen=True)
class RandomAxis:
    """One field of ``random:``: ``samples`` draws from a distribution, made once per sweep (module docstring)."""

    field: str
    distribution: str
    params: tuple
    samples: int = 1

    def draw(self, random_seed: int) -> list[object]:
        """The draws, one after the other from the field's own generator (the seed rule of the module)."""
        key = int(hashlib.sha256(self.field.encode()).hexdigest()[:8], 16)
        rng = np.random.default_rng(np.random.SeedSequence([random_seed, key]))
        out: list[object] = []
        for _ in range(self.samples):
            if self.distribution == "uniform":
                out.append(float(rng.uniform(*self.params)))
            elif self.distribution == "normal":
                out.append(float(rng.normal(*self.params)))
            elif self.distribution == "loguniform":
                lo, hi = self.params
                out.append(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))))
            else:  # choice
                out.append(self.params[int(rng.integers(len(self.params)))])
        return out


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (module docstring); ``data`` is the parsed YAML (what two specs are compared by)."""

    case: str
    controllers: tuple[str, ...]
    seeds: tuple[int, ...] = (0,)
    duration_s: object | None = None
    grid: tuple[tuple[str, tuple], ...] = ()
    #: Fields that vary together: one axis whose i-th point takes the i-th value of every field.
    zip: tuple[tuple[str, tuple], ...] = ()
    random: tuple[RandomAxis, ...] = ()
    set: tuple[tuple[str, object], ...] = ()
    random_seed: int = 0
    text: str = ""
    data: dict = field(default_factory=dict)

    @property
    def swept_fields(self) -> tuple[str, ...]:
        """The dotted fields that vary between runs: the grid's, then the random ones (summary.csv columns)."""
        return tuple(f for f, _ in self.grid) + tuple(f for f, _ in self.zip) + tuple(a.field for a in self.random)


def _bad(where: str, key: str, value: object, allowed: str) -> SpecError:
    return SpecError(f"invalid sweep spec{where}: {key} = {value!r}; allowed: {allowed}")


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _as_number(x: object) -> float | None:
    """A finite number, also written as text (YAML 1.1 reads 5.0e3 as a string, as config fields allow); else
    None."""
    if isinstance(x, bool) or not isinstance(x, (int, float, str)):
        return None
    try:
        value = float(x)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _fields_mapping(data: dict, key: str, where: str) -> dict:
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _bad(where, key, value, "a mapping of dotted configuration fields (e.g. admittance.rho)")
    for name in value:
        if not isinstance(name, str) or not name.strip():
            raise _bad(where, f"{key} key", name, "a dotted configuration field (e.g. admittance.rho)")
        if name in OWN_KEYS:
            raise _bad(where, f"{key}.{name}", value[name], f"the spec's own key `{OWN_KEYS[name]}` for {name}")
    return value


def _random_axis(name: str, value: object, where: str) -> RandomAxis:
    allowed = f"a mapping with one of {list(DISTRIBUTIONS)} and optionally samples (an integer >= 1)"
    if not isinstance(value, dict):
        raise _bad(where, f"random.{name}", value, allowed)
    dists = [k for k in value if k in DISTRIBUTIONS]
    unknown = [k for k in value if k not in DISTRIBUTIONS and k != "samples"]
    if unknown or len(dists) != 1:
        raise _bad(where, f"random.{name}", value, allowed)
    dist = dists[0]
    params = value[dist]
    samples = value.get("samples", 1)
    if not _is_int(samples) or not 1 <= samples <= MAX_PLAN_RUNS:
        raise _bad(where, f"random.{name}.samples", samples, f"an integer in [1, {MAX_PLAN_RUNS:,}] (the most runs a "
                   "sweep may plan)")  # fmt: skip
    if dist == "choice":
        ok = isinstance(params, list) and len(params) > 0
    else:
        numbers = [_as_number(p) for p in params] if isinstance(params, list) else []
        ok = len(numbers) == 2 and None not in numbers
        if ok:
            params = numbers
        if ok and dist in ("uniform", "loguniform"):
            ok = params[0] < params[1] and (dist == "uniform" or params[0] > 0)
        if ok and dist == "normal":
            ok = params[1] > 0
    if not ok:
        raise _bad(where, f"random.{name}.{dist}", value[dist], DISTRIBUTIONS[dist])
    return RandomAxis(name, dist, tuple(params), samples)


def _controllers(data: dict, where: str) -> tuple[str, ...]:
    controllers = data["controllers"]
    if (
        not isinstance(controllers, list)
        or not controllers
        or not all(isinstance(c, str) for c in controllers)
        or len(set(controllers)) != len(controllers)
    ):
        raise _bad(where, "controllers", controllers, "a non-empty list of distinct controller names")
    return tuple(controllers)


def _seeds(data: dict, where: str) -> tuple[int, ...]:
    value = data.get("seeds", 1)
    if _is_int(value) and value > MAX_PLAN_RUNS:
        raise _bad(where, "seeds", value, f"at most {MAX_PLAN_RUNS:,} seeds (the most runs a sweep may plan)")
    if _is_int(value) and value >= 1:
        return tuple(range(value))
    if isinstance(value, list) and value and all(_is_int(s) for s in value) and len(set(value)) == len(value):
        return tuple(value)
    raise _bad(where, "seeds", value, "a count (an integer >= 1) or a non-empty list of distinct integers")


def _lists(data: dict, key: str, where: str) -> dict:
    """``grid:`` or ``zip:``: dotted fields to non-empty lists of values (of one length for ``zip``)."""
    mapping = _fields_mapping(data, key, where)
    for name, values in mapping.items():
        if not isinstance(values, list) or not values:
            raise _bad(where, f"{key}.{name}", values, "a non-empty list of values")
    if key == "zip" and len({len(v) for v in mapping.values()}) > 1:
        raise _bad(where, "zip", {k: len(v) for k, v in mapping.items()}, "lists of one length (they vary together)")
    return mapping


def _each_field_once(sections: dict[str, dict], duration: object, where: str) -> None:
    seen: dict[str, str] = {}
    if duration is not None:
        seen["simulation.duration_s"] = "duration_s"
    for section, names in sections.items():
        for name in names:
            if name in seen:
                raise SpecError(
                    f"invalid sweep spec{where}: {section}.{name} is also given in {seen[name]}; allowed: each field "
                    "in one place"
                )
            seen[name] = f"{section}.{name}"


def _check_keys(data: object, where: str) -> None:
    if not isinstance(data, dict):
        raise _bad(where, "<top level>", data, f"a mapping with the keys {list(SPEC_KEYS)}")
    for key in data:
        if key not in SPEC_KEYS:
            raise SpecError(f"invalid sweep spec{where}: unknown key {key!r}; the keys are {list(SPEC_KEYS)}")
    for key in REQUIRED_KEYS:
        if key not in data:
            raise SpecError(f"invalid sweep spec{where}: missing key {key!r}; required: {list(REQUIRED_KEYS)}")


def parse_spec(text: str, where: str = "") -> SweepSpec:
    """Parse a spec's YAML text (``where``: " in FILE" for messages); shape and types only: the configuration
    fields and values are checked by :func:`plan_sweep`."""
    try:
        data = yaml_schema.load_yaml(text)
    except yaml_schema.SchemaError as e:
        raise SpecError(f"invalid sweep spec{where}: {e}") from None
    _check_keys(data, where)
    case = data["case"]
    if not (_is_int(case) and case >= 0) and not (isinstance(case, str) and case.strip()):
        raise _bad(where, "case", case, "a case number (cases/caseN.yaml) or a case file")
    controllers, seeds = _controllers(data, where), _seeds(data, where)
    random_seed = data.get("random_seed", 0)
    if not _is_int(random_seed) or not 0 <= random_seed < 2**32:
        raise _bad(where, "random_seed", random_seed, "an integer in [0, 2**32)")
    grid, zipped = _lists(data, "grid", where), _lists(data, "zip", where)
    random = {name: _random_axis(name, v, where) for name, v in _fields_mapping(data, "random", where).items()}
    fixed = _fields_mapping(data, "set", where)
    duration = data.get("duration_s")
    _each_field_once({"grid": grid, "zip": zipped, "random": random, "set": fixed}, duration, where)
    per_point = math.prod(len(v) for v in grid.values()) * math.prod(a.samples for a in random.values())
    size = len(controllers) * len(seeds) * per_point * next((len(v) for v in zipped.values()), 1)
    if size > MAX_PLAN_RUNS:
        raise SpecError(
            f"invalid sweep spec{where}: it plans {size:,} runs (controllers x seeds x grid x zip x random samples); "
            f"allowed: at most {MAX_PLAN_RUNS:,}"
        )
    return SweepSpec(
        case=str(case),
        controllers=controllers,
        seeds=seeds,
        duration_s=duration,
        grid=tuple((name, tuple(values)) for name, values in grid.items()),
        zip=tuple((name, tuple(values)) for name, values in zipped.items()),
        random=tuple(random.values()),
        set=tuple(fixed.items()),
        random_seed=random_seed,
        text=text,
        data=data,
    )


def load_spec(path: Path | str) -> SweepSpec:
    """Read and parse a spec file (:func:`parse_spec`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: it is a directory; allowed: a YAML file") from None
    except UnicodeDecodeError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: not a text (UTF-8 YAML) file") from None
    except OSError as e:
        raise SpecError(f"invalid sweep spec {str(path)!r}: {e.strerror}") from None
    return parse_spec(text, f" {str(path)!r}")


# ----------------------------------------------------------------------------------------------------------
# The plan: every run's configuration, built and validated before anything runs


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep: its id, controller, seed, swept values (as the configuration holds them)."""

    run_id: str
    controller: str
    seed: int
    point: tuple[tuple[str, object], ...]
    config: Config
    config_yaml: str


@dataclass
class SweepPlan:
    """The runs of a spec, in order (points, then controllers, then seeds); ``duplicates``: runs dropped because
    their configuration is another run's (a ``choice`` drawn twice, a grid value listed twice)."""

    spec: SweepSpec
    runs: list[PlannedRun]
    duplicates: int = 0


def run_id_of(config_yaml: str) -> str:
    """The id of a run: the first RUN_ID_LENGTH hex digits of the sha256 of its resolved configuration."""
    return hashlib.sha256(config_yaml.encode("utf-8")).hexdigest()[:RUN_ID_LENGTH]


def field_value(config: Config, dotted: str) -> object:
    """The value of a dotted configuration field, e.g. ``field_value(c, "admittance.rho")``."""
    value: object = config
    for part in dotted.split("."):
        value = getattr(value, part)
    return yaml_schema.plain(value)


def plan_sweep(spec: SweepSpec) -> SweepPlan:
    """Every run's configuration, built with ``config.replace`` and validated: a bad field, value, controller or
    seed raises :class:`~drake_vsadmit.config.ConfigError` with the message ``vsadmit run`` gives."""
    fixed: dict[str, object] = dict(spec.set)
    if spec.duration_s is not None:
        fixed["simulation.duration_s"] = spec.duration_s
    base = resolve_config(spec.case, fixed)
    # Controllers and seeds are checked once each (the messages of `vsadmit run --set controller=...`); each run
    # is then its point's configuration with them set, validated again as a whole.
    for controller in spec.controllers:
        replace(base, controller=controller)
    for seed in spec.seeds:
        replace(base, seed=seed)
    # Each axis is a list of points; a point is a tuple of (field, value) pairs (one pair but for zip).
    axes = [[((name, v),) for v in values] for name, values in spec.grid]
    if spec.zip:
        axes.append([tuple((name, values[i]) for name, values in spec.zip) for i in range(len(spec.zip[0][1]))])
    axes += [[((axis.field, v),) for v in axis.draw(spec.random_seed)] for axis in spec.random]
    runs: list[PlannedRun] = []
    seen: set[str] = set()
    duplicates = 0
    for combination in itertools.product(*axes):
        changes = dict(pair for point in combination for pair in point)
        point_config = replace(base, **changes) if changes else base
        point = tuple((name, field_value(point_config, name)) for name in spec.swept_fields)
        for controller in spec.controllers:
            for seed in spec.seeds:
                config = dataclasses.replace(point_config, controller=controller, seed=seed).validate()
                text = dump_config(config)
                run_id = run_id_of(text)
                if run_id in seen:
                    duplicates += 1
                    continue
                seen.add(run_id)
                runs.append(PlannedRun(run_id, controller, seed, point, config, text))
    return SweepPlan(spec, runs, duplicates)
