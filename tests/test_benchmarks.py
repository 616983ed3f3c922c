"""benchmarks/: the skeleton that the benchmark times as the framework's share of our tick (benchmarks/skeleton.py)
must stay the shape of our diagram: the same blocks, named the same, with the same ports."""

from benchmarks import bench
from drake_vsadmit.config import case_path, load_config
from drake_vsadmit.station.diagram import build_diagram


def _ports(system) -> tuple[list[str], list[str]]:
    inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    return inputs, outputs


def test_the_skeleton_has_our_blocks_and_ports():
    config = load_config(case_path("case1"))
    ours = build_diagram(config).systems
    diagram, _ = bench._floor_diagram(config, 0.05, skeleton=True)
    skeleton = {s.get_name(): s for s in diagram.GetSystems()}
    for name, system in ours.items():
        assert name in skeleton, f"the skeleton has no {name}"
        assert _ports(skeleton[name]) == _ports(system), name


def test_compare_runs_finds_a_changed_signal_and_metric(tmp_path):
    import json

    import numpy as np

    from benchmarks.compare_runs import compare

    for root in ("a", "b"):
        run = tmp_path / root / "case1" / "ltasmc"
        run.mkdir(parents=True)
        wall = 1.0 if root == "a" else 2.0
        (run / "metrics.json").write_text(json.dumps({"rms_force_error_N": 0.5, "wall_time_s": wall}))
        np.savez(run / "timeseries.npz", t=np.arange(3.0), F_n=np.array([0.0, 1.0, float("nan")]))
    assert compare(tmp_path / "a", tmp_path / "b") == []  # the wall time is not the run's; NaN equals NaN
    run_b = tmp_path / "b" / "case1" / "ltasmc"
    np.savez(run_b / "timeseries.npz", t=np.arange(3.0), F_n=np.array([0.0, np.nextafter(1.0, 2.0), float("nan")]))
    (run_b / "metrics.json").write_text(json.dumps({"rms_force_error_N": 0.5000000001, "wall_time_s": 2.0}))
    problems = compare(tmp_path / "a", tmp_path / "b")
    assert any("signal F_n" in p for p in problems) and any("metric rms_force_error_N" in p for p in problems)
