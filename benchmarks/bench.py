"""The speed benchmark (a script, not a test): our runs against Drake's own C++ floor, measured in one go.

Usage, from the repository's root (``make bench`` runs the first line)::

    python -m benchmarks.bench                       # everything below, 3 repeats, writes docs/performance.md
    python -m benchmarks.bench --repeat 5 --duration 20 --no-write
    python -m benchmarks.bench --trees OLD_TREE NEW_TREE ...   # Case 1 LTASMC in other source trees, interleaved
    python -m benchmarks.bench --paper-suite         # also time `vsadmit paper --seeds 6` (about as long as make run)

What it measures, every figure a median over ``--repeat`` runs made in turn (A B C A B C ...), each run in a
fresh process (so that its peak memory is its own):

- **floor**: the same plant and surface (:func:`drake_vsadmit.model.robot.add_robot_and_surface`), the same URDF and
  integrator settings (the case's SimulatorConfig: RK3, error control at 1e-4), driven by Drake's C++
  ``InverseDynamicsController`` on a controller plant through a 1 kHz ``ZeroOrderHold``, tracking a smooth joint
  trajectory (a C²-cubic spline through the inverse kinematics of the task's desired path pressed F_d/K_e into
  the plane, so that the tool touches the surface as in our runs), with one state logger at 1 kHz.  No Python
  system.
- **skeleton**: the floor + seven do-nothing Python systems with the names, ports, events, Evals and plant queries
  of our blocks (``benchmarks/skeleton.py``): what being Python LeafSystems costs, with none of our arithmetic.
- **ours**: Case 1 with each controller (ltasmc, ltasmc-noadm, asmc, pvfc) and Case 3 with LTASMC, by
  :func:`drake_vsadmit.running.simulate.run_simulation`.
- for each: the wall time of ``Simulator.AdvanceTo`` (what the ratio to the floor uses), CPU time, real-time
  factor, integrator steps and derivative evaluations, the whole process's wall time (start to exit, imports and
  set-up included) and its peak resident memory.
- **per-system cost** (µs per 1 kHz tick): one more run of each case with every Python callback of our systems
  (discrete updates, output ports, cache entries) timed through Python's profiling hook
  (:class:`CallbackProfiler`), exclusive of the callbacks it triggers (an input's
  upstream Python port is the upstream system's time), then one more simulated second with every input-port
  and cache Eval counted.  What a callback's Evals make Drake compute (e.g. the plant's forward dynamics
  behind the force sensor's reaction forces) is the calling system's time.  "Drake and plant" is the rest of
  AdvanceTo: integration, event dispatch, the logger, and the entry into each Python callback.  The timers add
  to the total; that run is not the timing run.
- **unit costs** of the framework that bound what a Python LeafSystem can cost (a discrete update, an output
  port callback, a vector Eval, the body-poses Eval, the controller model's plant queries, the plant's forward
  dynamics behind the force sensor), so the table says where the remaining time goes: counts per tick times
  these units.
- **first run after install**: the time the install takes to compile the kernels (``setup.py build_ext`` into a
  temporary folder) and a short run as a whole process (nothing is compiled at run time).

The machine is whatever runs this; it is not necessarily quiet (other processes share its cores), which the
spread (min-max) shows.  The table goes between the markers of docs/performance.md (``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "docs" / "performance.md"
BEGIN, END = "<!-- bench.py: begin generated -->", "<!-- bench.py: end generated -->"
#: The runs, in the order of the table: name -> (case file, controller), None for the floor.
SKELETON = "skeleton"
RUNS: dict[str, tuple[str, str] | None] = {
    "floor": None,
    # the floor + the do-nothing Python systems of benchmarks/skeleton.py: the framework's share of our tick
    SKELETON: (SKELETON, None),
    "case1 ltasmc": ("case1", "ltasmc"),
    "case1 ltasmc-noadm": ("case1", "ltasmc-noadm"),
    "case1 asmc": ("case1", "asmc"),
    "case1 pvfc": ("case1", "pvfc"),
    "case3 ltasmc": ("case3", "ltasmc"),
}


# ----------------------------------------------------------------------------------------------------------
# Children: each runs in its own process and prints one JSON line.


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def _floor_diagram(config, duration_s: float, skeleton: bool = False):
    """Plant and surface + Drake's InverseDynamicsController at 1 kHz tracking the task's joint path; with
    ``skeleton``, also the do-nothing Python systems of benchmarks/skeleton.py and their log sink (which logs the
    plant's state in place of the floor's logger)."""
    import numpy as np
    from pydrake.math import RotationMatrix
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import JacobianWrtVariable
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource, ZeroOrderHold
    from pydrake.trajectories import PiecewisePolynomial

    from drake_vsadmit.geometry.trajectory import desired_force, desired_tool_position
    from drake_vsadmit.model.robot import add_arm, add_robot_and_surface

    def arm_plant() -> MultibodyPlant:  # the arm alone, as the controller's plant (no Python system)
        plant = MultibodyPlant(0.0)
        add_arm(plant, config.robot)
        plant.Finalize()
        return plant

    plant = arm_plant()
    ctx, W = plant.CreateDefaultContext(), plant.world_frame()
    frame = plant.GetFrameByName(config.robot.tool_tip_frame)
    plant.SetPositions(ctx, config.robot.q0_rad)
    R_WT = frame.CalcPoseInWorld(ctx).rotation().matrix()  # the tool orientation the task holds
    n_W = np.array([0.0, 0.0, 1.0])
    # Joint path: Newton steps on the tool pose (R_WT held, the desired point pressed F_d/K_e into the plane).
    times = np.arange(0.0, duration_s + 0.05, 0.01)
    q = np.asarray(config.robot.q0_rad, dtype=float)
    path = []
    for t in times:
        p, _, _ = desired_tool_position(float(t), config.trajectory)
        p = p - desired_force(float(t), config.trajectory) / config.surface.stiffness_N_per_m * n_W
        for _ in range(20):
            plant.SetPositions(ctx, q)
            X = frame.CalcPoseInWorld(ctx)
            aa = (RotationMatrix(R_WT) @ X.rotation().inverse()).ToAngleAxis()
            err = np.concatenate((aa.angle() * aa.axis(), p - X.translation()))
            if np.linalg.norm(err) < 1e-12:
                break
            J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, frame, np.zeros(3), W, W)
            q = q + np.linalg.solve(J, err)
        path.append(q.copy())
    n = len(q)
    trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, np.array(path).T, np.zeros(n),
                                                                          np.zeros(n))  # fmt: skip
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, config)
    source = builder.AddSystem(TrajectorySource(trajectory, output_derivative_order=1))
    controller = builder.AddSystem(
        InverseDynamicsController(arm_plant(), np.full(n, 400.0), np.zeros(n), np.full(n, 40.0), False)
    )
    hold = builder.AddSystem(ZeroOrderHold(config.control.period_s, n))
    state = robot.plant.get_state_output_port(robot.arm)
    builder.Connect(state, controller.get_input_port_estimated_state())
    builder.Connect(source.get_output_port(), controller.get_input_port_desired_state())
    builder.Connect(controller.get_output_port_control(), hold.get_input_port())
    builder.Connect(hold.get_output_port(), robot.plant.get_actuation_input_port(robot.arm))
    if skeleton:
        from benchmarks.skeleton import add_skeleton  # noqa: PLC0415

        add_skeleton(builder, robot, config, arm_plant())
    else:
        LogVectorOutput(state, builder, publish_period=config.control.period_s)
    return builder.Build(), robot


def child_run(spec: dict) -> dict:
    """One timed run: the floor or one of ours."""
    from drake_vsadmit.config import case_path, load_config, replace

    duration = float(spec["duration_s"])
    if spec["case"] in (None, SKELETON):
        from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

        config = load_config(case_path("case1"))
        diagram, robot = _floor_diagram(config, duration, skeleton=spec["case"] == SKELETON)
        simulator = Simulator(diagram)
        ApplySimulatorConfig(config.simulation.simulator, simulator)
        robot.plant.SetPositions(robot.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), robot.arm,
                                 config.robot.q0_rad)  # fmt: skip
        simulator.Initialize()
        wall0, cpu0 = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(duration)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        integrator = simulator.get_integrator()
        steps, derivs = integrator.get_num_steps_taken(), integrator.get_num_derivative_evaluations()
    else:  # what run_simulation does, with AdvanceTo alone timed (wall and CPU) as for the floor
        from drake_vsadmit.running.simulate import add_kinematics, build_diagram, collect_timeseries, make_simulator

        config = replace(load_config(case_path(spec["case"])), controller=spec["controller"])
        built = build_diagram(config)
        simulator = make_simulator(built, config)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(duration)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        add_kinematics(built, collect_timeseries(built, simulator.get_context()))  # in the peak memory
        integrator = simulator.get_integrator()
        steps, derivs = integrator.get_num_steps_taken(), integrator.get_num_derivative_evaluations()
    return {"wall_s": wall, "cpu_s": cpu, "steps": int(steps), "derivs": int(derivs), "peak_mb": _peak_rss_mb()}


def _python_systems(diagram) -> dict:
    """The diagram's systems defined in Python (ours or the skeleton's), by instance."""
    return {s: s.get_name() for s in diagram.GetSystems() if not type(s).__module__.startswith("pydrake")}


def _code_objects(classes) -> set:
    """Every code object of the classes' own functions, nested ones (the port closures) included."""
    codes: set = set()

    def add(code) -> None:
        codes.add(code)
        for const in code.co_consts:
            if hasattr(const, "co_consts"):
                add(const)

    for cls in classes:
        for klass in cls.__mro__:
            if klass.__module__.startswith(("pydrake", "builtins")):
                continue
            for member in vars(klass).values():
                function = getattr(member, "__func__", member)  # staticmethod, classmethod
                function = getattr(function, "fget", function)  # property
                if hasattr(function, "__code__"):
                    add(function.__code__)
    return codes


class CallbackProfiler:
    """Exclusive wall time of every Python system's callbacks, and its input-port and cache Evals, through
    Python's profiling hook (``sys.setprofile``): nothing of pydrake is replaced.

    A callback is a call of one of the systems' own functions that Drake makes from C++ (its Python caller is
    inside a C call at that moment: ``AdvanceTo``, or an ``Eval`` that reaches another system).  Its time counts
    for its system less the callbacks it triggers; the functions it calls itself (kernels, the arm model) are
    its system's.  An Eval counts for the system whose own code calls it.  The hook itself costs time in every
    Python call, so the instrumented run is not the timing run."""

    def __init__(self, diagram):
        import pydrake.systems.framework as fw

        self.names = _python_systems(diagram)
        self.codes = _code_objects({type(s) for s in self.names})
        self.evals_fn = {fw.InputPort.Eval.__func__, fw.CacheEntry.Eval.__func__}
        self.count_evals = False
        self.time_of: defaultdict = defaultdict(float)
        self.calls: Counter = Counter()
        self.evals: Counter = Counter()
        self._c_callers: list = []  # the Python frame of each C call under way
        self._entries: list = []  # [frame, system, start, time of the callbacks it triggered]

    def _system_of(self, frame):
        system = frame.f_locals.get("self")
        return system if system in self.names else None

    def __call__(self, frame, event, arg) -> None:
        if event == "c_call":
            self._c_callers.append(frame)
            if self.count_evals and arg in self.evals_fn and self._entries and frame.f_code in self.codes:
                self.evals[self._entries[-1][1]] += 1
        elif event in ("c_return", "c_exception"):
            if self._c_callers:
                self._c_callers.pop()
        elif event == "call":
            if frame.f_code in self.codes and self._c_callers and self._c_callers[-1] is frame.f_back:
                system = self._system_of(frame)
                if system is not None:
                    self._entries.append([frame, system, time.perf_counter(), 0.0])
        elif event == "return" and self._entries and self._entries[-1][0] is frame:
            _, system, start, nested = self._entries.pop()
            spent = time.perf_counter() - start
            self.time_of[system] += spent - nested
            self.calls[system] += 1
            if self._entries:
                self._entries[-1][3] += spent

    def advance(self, simulator, t: float) -> float:
        """``simulator.AdvanceTo(t)`` under the hook; its wall time [s]."""
        start = time.perf_counter()
        sys.setprofile(self)
        try:
            simulator.AdvanceTo(t)
        finally:
            sys.setprofile(None)
        return time.perf_counter() - start


def child_profile(spec: dict) -> dict:
    """One run with every Python callback of our systems timed (exclusive) and every Eval counted."""
    from drake_vsadmit.config import case_path, load_config, replace
    from drake_vsadmit.running.simulate import build_diagram, make_simulator

    if spec["case"] == SKELETON:  # the same instruments on the skeleton: its counts per tick are ours
        from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

        config = load_config(case_path("case1"))
        diagram, robot = _floor_diagram(config, float(spec["duration_s"]) + 1.0, skeleton=True)
        simulator = Simulator(diagram)
        ApplySimulatorConfig(config.simulation.simulator, simulator)
        robot.plant.SetPositions(robot.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), robot.arm,
                                 config.robot.q0_rad)  # fmt: skip
        simulator.Initialize()
    else:
        config = replace(load_config(case_path(spec["case"])), controller=spec["controller"])
        built = build_diagram(config)
        simulator, diagram = make_simulator(built, config), built.diagram
    profiler = CallbackProfiler(diagram)
    duration = float(spec["duration_s"])
    total = profiler.advance(simulator, duration)
    ticks = duration / config.control.period_s
    us = {s: profiler.time_of[s] / ticks * 1e6 for s in profiler.time_of}
    per_tick = {s: profiler.calls[s] / ticks for s in profiler.calls}
    # Then one more simulated second with the Evals counted (the counting would slow the timing above).
    profiler.count_evals = True
    profiler.advance(simulator, duration + 1.0)
    counted_ticks = 1.0 / config.control.period_s
    return {
        "total_us": total / ticks * 1e6,
        "systems": {
            profiler.names[s]: {"us": us[s], "calls": per_tick[s], "evals": profiler.evals[s] / counted_ticks}
            for s in us
        },
    }


def child_units(_spec: dict) -> dict:
    """Unit costs of the framework (µs): what a Python LeafSystem cannot go below."""
    import numpy as np
    from pydrake.common.value import AbstractValue
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_vsadmit.config import case_path, load_config
    from drake_vsadmit.running.simulate import build_diagram, make_simulator

    x8 = np.arange(8.0)

    class Source(LeafSystem):
        def __init__(self, python: bool):
            super().__init__()
            if python:
                self.DeclareVectorOutputPort("y", 8, lambda context, out: out.SetFromVector(x8),
                                             prerequisites_of_calc={self.time_ticket()})  # fmt: skip

    class Sink(LeafSystem):
        def __init__(self, ports: int, evaluate: bool):
            super().__init__()
            self._ports = [self.DeclareVectorInputPort(f"u{i}", 8) for i in range(ports)]
            self._evaluate = evaluate
            self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)

        def _update(self, context, discrete_state):
            if self._evaluate:
                for port in self._ports:
                    port.Eval(context)

    def per_tick(sinks: int, ports: int, evaluate: bool, python_sources: bool, seconds: float = 4.0) -> float:
        builder = DiagramBuilder()
        for _ in range(sinks):
            sink = builder.AddSystem(Sink(ports, evaluate))
            for i in range(ports):
                if python_sources:
                    source = builder.AddSystem(Source(True))
                else:
                    source = builder.AddSystem(ConstantVectorSource(x8))
                builder.Connect(source.get_output_port(0), sink.get_input_port(i))
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        return (time.perf_counter() - start) / (seconds * 1e3) * 1e6

    def timeit(fn, n: int = 20000) -> float:
        fn()
        start = time.perf_counter()
        for _ in range(n):
            fn()
        return (time.perf_counter() - start) / n * 1e6

    empty = per_tick(1, 0, False, False)
    update = (per_tick(9, 0, False, False) - empty) / 8
    evals = (per_tick(1, 8, True, False) - empty) / 8
    python_port = (per_tick(1, 8, True, True) - per_tick(1, 8, True, False)) / 8
    config = load_config(case_path("case1"))
    built = build_diagram(config)
    simulator = make_simulator(built, config)
    simulator.AdvanceTo(3.5)
    root = simulator.get_context()
    force = built.cell.force_sensor
    context = force.GetMyContextFromRoot(root)
    poses = force.GetInputPort("body_poses")
    controller = built.control.controller
    c_context = controller.GetMyContextFromRoot(root)
    x = controller.GetInputPort("state").Eval(c_context)
    s, Z = controller.GetInputPort("s").Eval(c_context), controller.GetInputPort("Z").Eval(c_context)
    model = built.control.model
    value = AbstractValue.Make(np.zeros(3))
    # The plant's forward dynamics and reaction forces that the force sensor's reaction_forces Eval makes Drake
    # compute once per tick (at the tick's state with the previous torque; the floor has no such evaluation):
    # a plant whose actuation is fixed anew each time, minus the fixing and the cached Eval.
    from pydrake.systems.framework import DiagramBuilder as Builder

    from drake_vsadmit.model.robot import add_robot_and_surface

    plant_builder = Builder()
    robot = add_robot_and_surface(plant_builder, config)
    plant_diagram = plant_builder.Build()
    plant_context = robot.plant.GetMyMutableContextFromRoot(plant_diagram.CreateDefaultContext())
    state = built.robot.plant.get_state_output_port(built.robot.arm).Eval(
        built.robot.plant.GetMyContextFromRoot(root)
    )  # the tick's state, in contact with the surface
    robot.plant.SetPositionsAndVelocities(plant_context, robot.arm, state)
    actuation = robot.plant.get_actuation_input_port(robot.arm)
    reactions = robot.plant.get_reaction_forces_output_port()
    torques = [np.zeros(model.num_joints), np.full(model.num_joints, 0.1)]
    flip = [0]

    def fix() -> None:
        flip[0] ^= 1
        actuation.FixValue(plant_context, torques[flip[0]])

    fixing = timeit(fix)
    dynamics = timeit(lambda: (fix(), reactions.Eval(plant_context))) - fixing - timeit(lambda: reactions.Eval(
        plant_context))  # fmt: skip
    return {
        "python discrete update": update,
        "vector input Eval (C++ source)": evals,
        "Python output port callback": python_port,
        "body-poses Eval (std::vector<RigidTransform> to Python)": timeit(lambda: poses.Eval(context)),
        "controller model: plant queries and feature kinematics (ArmModel.evaluate)": timeit(
            lambda: model.evaluate(x[: model.num_joints], x[model.num_joints :], s, Z)
        ),
        "AbstractValue.get_value": timeit(value.get_value),
        "plant forward dynamics and reaction forces behind the force sensor's reaction_forces Eval (C++)": dynamics,
    }


CHILDREN = {"run": child_run, "profile": child_profile, "units": child_units}


# ----------------------------------------------------------------------------------------------------------
# The parent: runs the children, takes medians, writes the table.


def run_child(kind: str, spec: dict, tree: Path | None = None) -> dict:
    """One child process (``python -P -m benchmarks.bench --child KIND SPEC``), its result and its wall time.

    ``-P`` keeps the working directory off ``sys.path``, so the package ``drake_vsadmit`` is the one of ``tree``
    (first on ``PYTHONPATH``, and the working directory) when given, else the one the caller's ``PYTHONPATH``
    names, else this checkout's; ``benchmarks`` is this checkout's unless one of those has its own."""
    path = [str(tree)] if tree else []
    path += [*filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep)), str(REPO)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-P", "-m", "benchmarks.bench", "--child", kind, json.dumps(spec)],
        capture_output=True, text=True, env=env, cwd=tree or REPO, check=False,
    )  # fmt: skip
    if proc.returncode != 0:
        raise RuntimeError(f"bench child {kind} {spec} failed:\n{proc.stderr[-3000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["process_s"] = time.perf_counter() - start
    return result


def _median(rows: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _tick_table(runs: dict[str, list[dict]], duration: float, period: float) -> list[str]:
    floor = _median(runs["floor"], "wall_s")
    lines = [
        "| run | AdvanceTo wall [s] (min-max) | ms per tick | ratio to floor | real-time factor | CPU [s] | steps | "
        "derivative evaluations | process wall [s] | peak memory [MB] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, rows in runs.items():
        wall = _median(rows, "wall_s")
        spread = f"{min(r['wall_s'] for r in rows):.2f}-{max(r['wall_s'] for r in rows):.2f}"
        lines.append(
            f"| {name} | {wall:.2f} ({spread}) | {wall / (duration / period) * 1e3:.3f} | {wall / floor:.2f} | "
            f"{duration / wall:.1f} | {_median(rows, 'cpu_s'):.2f} | {_median(rows, 'steps'):.0f} | "
            f"{_median(rows, 'derivs'):.0f} | {_median(rows, 'process_s'):.1f} | {_median(rows, 'peak_mb'):.0f} |"
        )
    return lines


def _profile_table(profiles: dict[str, list[dict]], runs: dict[str, list[dict]], duration: float,
                   period: float) -> list[str]:  # fmt: skip
    names = list(profiles)
    systems: list[str] = []
    for rows in profiles.values():
        for row in rows:
            systems += [s for s in row["systems"] if s not in systems]
    lines = [
        "| system (µs per tick; Python callbacks per tick, Evals per tick) | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]

    def cell(name: str, system: str) -> str:
        rows = [r["systems"][system] for r in profiles[name] if system in r["systems"]]
        if not rows:
            return "-"
        return f"{_median(rows, 'us'):.1f} ({_median(rows, 'calls'):.0f}; {_median(rows, 'evals'):.0f})"

    for system in systems:
        lines.append(f"| {system} | " + " | ".join(cell(n, system) for n in names) + " |")
    sums = {n: statistics.median(sum(s["us"] for s in r["systems"].values()) for r in profiles[n]) for n in names}
    totals = {n: _median(profiles[n], "total_us") for n in names}
    lines.append("| **our systems** | " + " | ".join(f"**{sums[n]:.1f}**" for n in names) + " |")
    lines.append(
        "| Drake and plant (the rest of AdvanceTo) | " + " | ".join(f"{totals[n] - sums[n]:.1f}" for n in names) + " |"
    )
    lines.append("| AdvanceTo, instrumented | " + " | ".join(f"{totals[n]:.1f}" for n in names) + " |")
    ticks = duration / period
    plain = {n: _median(runs[n], "wall_s") / ticks * 1e6 for n in names if n in runs}
    lines.append("| AdvanceTo, the timing runs | " + " | ".join(f"{plain.get(n, float('nan')):.1f}" for n in names)
                 + " |")  # fmt: skip
    floor = _median(runs["floor"], "wall_s") / ticks * 1e6
    lines.append("| the floor's whole tick | " + " | ".join(f"{floor:.1f}" for _ in names) + " |")
    return lines


def write_block(path: Path, block: list[str]) -> None:
    """Replace the generated block of ``path`` (between the markers), keeping the rest."""
    text = path.read_text() if path.is_file() else f"# Performance\n\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text += f"\n{BEGIN}\n{END}\n"
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(head + BEGIN + "\n" + "\n".join(block) + "\n" + END + tail)


def time_trees(trees: list[Path], repeat: int, duration: float) -> None:
    """Case 1 LTASMC in each source tree (a folder with drake_vsadmit/, urdf/, cases/), interleaved."""
    spec = {"case": "case1", "controller": "ltasmc", "duration_s": duration}
    results: dict[Path, list[dict]] = {t: [] for t in trees}
    for tree in trees:  # a first run outside the timings (a tree that compiles anything at run time does it here)
        run_child("run", {**spec, "duration_s": 0.1}, tree=tree)
    for _ in range(repeat):
        for tree in trees:
            results[tree].append(run_child("run", spec, tree=tree))
    ticks = duration / 1e-3
    first = results[trees[0]]
    print(f"| tree | ms per tick, median (min-max) | CPU ms per tick | vs {trees[0].name}, median of paired ratios |")
    print("|---|---|---|---|")
    for tree, rows in results.items():
        walls = [r["wall_s"] / ticks * 1e3 for r in rows]
        # Each round runs every tree once, in turn: the ratio within a round cancels the machine's drift.
        ratio = statistics.median(r["wall_s"] / f["wall_s"] for r, f in zip(rows, first, strict=True))
        print(f"| {tree.name} | {statistics.median(walls):.3f} ({min(walls):.3f}-{max(walls):.3f}) | "
              f"{_median(rows, 'cpu_s') / ticks * 1e3:.3f} | {ratio:.3f} |")  # fmt: skip


def _kernel_build_s() -> float:
    """Wall time of compiling drake_vsadmit/model/_kernels.c as ``pip install`` does (setup.py build_ext)."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "setup.py", "-q", "build_ext", "--force", "--build-lib", tmp, "--build-temp", tmp],
            cwd=REPO, check=True, capture_output=True,
        )  # fmt: skip
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run (default 20)")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each case (default 3)")
    parser.add_argument("--runs", default=",".join(RUNS), help=f"comma-separated subset of: {', '.join(RUNS)}")
    parser.add_argument("--no-profile", action="store_true", help="skip the per-system table")
    parser.add_argument("--no-write", action="store_true", help="print the table only")
    parser.add_argument("--out", type=Path, default=OUT, help=f"the Markdown file (default {OUT.relative_to(REPO)})")
    parser.add_argument("--paper-suite", action="store_true", help="also time `vsadmit paper --seeds 6` once")
    parser.add_argument("--trees", type=Path, nargs="+", help="time Case 1 LTASMC in these source trees instead")
    parser.add_argument("--child", nargs=2, metavar=("KIND", "SPEC"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        kind, spec = args.child
        print(json.dumps(CHILDREN[kind](json.loads(spec))))
        return
    if args.trees:
        time_trees([t.resolve() for t in args.trees], args.repeat, args.duration)
        return
    names = [n.strip() for n in args.runs.split(",")]
    if "floor" not in names:
        names.insert(0, "floor")
    unknown = set(names) - set(RUNS)
    if unknown:
        parser.error(f"unknown runs {sorted(unknown)}; allowed: {', '.join(RUNS)}")
    started = datetime.now(UTC)
    # A warm-up outside the timings (the OS file cache).
    run_child("run", {"case": "case1", "controller": "ltasmc", "duration_s": 0.05})
    runs: dict[str, list[dict]] = {n: [] for n in names}
    for i in range(args.repeat):
        for name in names:
            case = RUNS[name]
            spec = {"case": None if case is None else case[0], "controller": None if case is None else case[1],
                    "duration_s": args.duration}  # fmt: skip
            runs[name].append(run_child("run", spec))
            print(f"[{i + 1}/{args.repeat}] {name}: {runs[name][-1]['wall_s']:.2f} s", flush=True)
    period = 1e-3
    block = [
        f"Generated by `python -m benchmarks.bench` on {started:%Y-%m-%d %H:%M} UTC: {os.cpu_count()} cores, "
        f"{_cpu_model()}, Python {platform.python_version()}.  The machine was not necessarily quiet (other "
        f"processes share its cores): medians of {args.repeat} runs of {args.duration:g} simulated seconds each, "
        "run in turn, each in a fresh process; min-max shows the spread.",
        "",
        *_tick_table(runs, args.duration, period),
    ]
    if not args.no_profile:
        profiles: dict[str, list[dict]] = {}
        for name in names[1:]:
            case, controller = RUNS[name]
            profiles[name] = [run_child("profile", {"case": case, "controller": controller, "duration_s": min(
                args.duration, 10.0)}) for _ in range(max(1, min(args.repeat, 3)))]  # fmt: skip
            print(f"profiled {name}", flush=True)
        units = run_child("units", {})
        block += [
            "",
            "Per-system cost, µs per 1 kHz tick (median of the instrumented runs, each "
            f"{min(args.duration, 10.0):g} s): exclusive time of each system's Python callbacks, with the number "
            "of its callbacks and of its input-port and cache Evals per tick.  What an Eval makes Drake compute is "
            "the calling system's time; the entry into each callback is in the rest.",
            "",
            *_profile_table(profiles, runs, args.duration, period),
            "",
            "Unit costs of the framework on this machine (µs, each measured in isolation):",
            "",
            "| what | µs |",
            "|---|---|",
            *(f"| {k} | {v:.2f} |" for k, v in units.items() if k != "process_s"),
        ]
    first = run_child("run", {"case": "case1", "controller": "ltasmc", "duration_s": 1.0})
    block += [
        "",
        f"First run after install: nothing is compiled at run time (the kernels are C, built by the install); "
        f"compiling them took {_kernel_build_s():.1f} s here (`setup.py build_ext`, part of `pip install`), and a "
        f"1 s Case 1 run took {first['process_s']:.1f} s as a whole process, imports included.",
    ]
    if args.paper_suite:
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([str(Path(sys.executable).with_name("vsadmit")), "paper", "--seeds", "6", "--out", out],
                           check=True, stdout=subprocess.DEVNULL)  # fmt: skip
            block += ["", f"`vsadmit paper --seeds 6` (what `make run` runs): {time.perf_counter() - start:.0f} s."]
    print("\n".join(block))
    if not args.no_write:
        write_block(args.out, block)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
