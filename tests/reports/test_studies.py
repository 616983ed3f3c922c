"""The studies' analysis on synthetic sweep folders: the numbers in docs/studies.md come from the runs.

Each study's real spec is planned (so the specs in studies/ stay valid), and its summary.csv is filled with
metrics from a known model; the document must then say what that model implies (where a controller fails, the
tangential error against the kinematic lag) and show every study's table and figure.
"""

import csv
import shutil

import pytest

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.reports import studies, study_analyses
from drake_vsadmit.running.sweep import SPEC_FILE, SUMMARY_FILE, summary_columns
from drake_vsadmit.running.sweep_spec import load_spec, plan_sweep


def _model_metrics(run, config) -> dict[str, float]:
    """A made-up but deterministic response: force error grows with the latency (0.5 N at 49 ms), PVFC twice as
    much; the tangential error is exactly the kinematic lag; everything else a function of the run."""
    cam, tr, c = config.camera, config.trajectory, config.control
    scale = 2.0 if run.controller == "pvfc" else 1.0
    v = tr.circle_radius_m * tr.circle_rate_rad_per_s
    age = study_analyses.closed_form_feature_age_s(cam.sample_period_s, cam.latency_s, c.period_s)
    lag = v * age
    metrics = {key: 0.1 + 0.01 * run.seed for key in METRICS}
    metrics.update(
        convergence_time_s=0.9 + cam.latency_s,
        max_force_error_N=scale * (0.01 + 10.0 * cam.latency_s),
        rms_force_error_N=0.1 * scale * (0.01 + 10.0 * cam.latency_s) + config.surface.friction,
        rms_tangential_error_m=lag,
        mean_feature_age_s=age,
        rms_tangential_force_N=10.0 * config.surface.friction,
        # the paper's law loses contact from mu = 0.2 on; a remedy never does
        contact_lost_s=1.0 if c.friction_compensation == "none" and config.surface.friction >= 0.2 else 0.0,
    )
    return metrics


def _write_sweep(folder, spec_path):
    spec = load_spec(spec_path)
    plan = plan_sweep(spec)
    folder.mkdir(parents=True)
    shutil.copyfile(spec_path, folder / SPEC_FILE)
    columns = summary_columns(spec)
    with (folder / SUMMARY_FILE).open("w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        for run in plan.runs:
            row = {"run_id": run.run_id, "controller": run.controller, "seed": run.seed, "status": "ok", "error": ""}
            row.update({k: v for k, v in run.point})
            row.update(_model_metrics(run, run.config))
            row["wall_time_s"] = 1.0
            sat = run.config.saturation
            adm_at_6 = run.controller == "ltasmc" and sat.enabled and sat.tau_max_Nm[0] == 6
            if adm_at_6 and spec_path.stem == "torque_limit":
                # the ADM run at ±6 Nm: pushed into the surface, then a feature leaves the image
                row.update(status="failed", error="camera: a feature left the image at 0.62 s",
                           max_normal_force_N=101.0, max_normal_force_time_s=0.5, convergence_time_s="")
            writer.writerow({k: row.get(k, "") for k in columns})
    return len(plan.runs)


@pytest.fixture(scope="module")
def doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("studies")
    n = 0
    for study in studies.STUDIES:
        for spec_name in study.specs:
            n += _write_sweep(out / spec_name, study_analyses.STUDIES_DIR / f"{spec_name}.yaml")
    doc = out / "docs" / "studies.md"
    studies.write_studies_doc(out, doc, [], [("1 worker", 60.0), ("2 workers", 100.0)], "test", 1.0)
    return doc.read_text(), n


def test_every_study_has_its_section_table_and_figure(doc):
    text, n = doc
    for study in studies.STUDIES:
        assert f"## {study.title}" in text
    assert "Not run" not in text
    assert text.count("![") >= 6
    assert "| 2 workers | 100 |" in text


def test_study_1_says_where_each_controller_fails(doc):
    """Max force error 0.01 + 10 L (PVFC twice): LTASMC exceeds 0.5 N only at 66 ms, PVFC from 33 ms."""
    text, _ = doc
    case1 = text[text.index("**case1**"): text.index("**case3**")]
    ltasmc = case1[case1.index("LTASMC fails at"): case1.index(";", case1.index("LTASMC fails at"))]
    assert "66 ms" in ltasmc and "33 ms" not in ltasmc
    pvfc = case1[case1.index("PVFC fails at"):].split(".")[0]
    assert "33 ms" in pvfc and "66 ms" in pvfc and "10 ms" not in pvfc


def test_study_1_compares_the_tangential_error_with_the_kinematic_lag(doc):
    """The synthetic tangential error is the lag itself: every ratio is 1.00."""
    text, _ = doc
    sentence = text[text.index("divided by the kinematic lag"):].split("(1 means")[0]
    assert "1.00–1.00" in sentence
    assert "to within 0 % in every cell" in text and "would be 1.5× too old at 1000 Hz" in text


def test_friction_study_says_where_each_controller_and_remedy_loses_regulation(doc):
    """The synthetic paper's law loses contact from μ = 0.2 (kept at 0.15); the remedies keep it to 0.5."""
    text, _ = doc
    section = text[text.index("## 3. Friction"): text.index("## 3b.")]
    ltasmc = section[section.index("- LTASMC:"):].splitlines()[0]
    assert "`none` lost at μ = 0.2 (kept at 0.15) (predicted μ* = 0.145)" in ltasmc
    assert "`measured_wrench` kept up to μ = 0.5" in ltasmc and "`observer` kept up to μ = 0.5" in ltasmc
    # the goal verdict follows the numbers: 0.025 mm is within 0.1 mm, 0.501 N of force error is not within 0.02 N
    assert "LTASMC 0.025 mm and 0.501 N, contact kept" in section and "goal not met" in section
    case3 = text[text.index("## 3b."):]
    assert "`none` lost at μ = 0.3 (kept at 0.1)" in case3  # Case 3's grid has no 0.15 or 0.2


def test_header_credits_the_command_only_with_the_studies_it_ran(tmp_path):
    """A section read from an earlier command's sweeps is named as such, not credited to this command."""
    pixels = next(s for s in studies.STUDIES if s.name == "pixels")
    noise = next(s for s in studies.STUDIES if s.name == "noise")
    for study in (pixels, noise):
        for spec_name in study.specs:
            (tmp_path / spec_name).mkdir()
            (tmp_path / spec_name / "summary.csv").write_text("run_id\n")
    header = studies.studies_header(tmp_path, [studies.StudyRun(pixels, 16, 0, 1.0)], "vsadmit studies --only pixels",
                                    65.0, scaling_measured=False)
    ran, earlier = header.split("That command ran")[1].split("The sections")
    assert f'"{pixels.title}"' in ran and noise.title not in ran
    assert f'"{noise.title}"' in earlier and pixels.title not in earlier
    assert "stiffness" not in header.lower()  # a study with no sweeps at all is neither (its section says "Not run")
    assert "from an earlier command" in header
    none_run = studies.studies_header(tmp_path, [], "vsadmit studies --doc-only", 1.0, scaling_measured=True)
    assert "ran no sweep" in none_run and f'"{pixels.title}"' in none_run.split("The sections")[1]


def test_torque_study_names_the_adm_failure_and_the_gains_that_cancel_it(doc):
    text, _ = doc
    section = text[text.index("## 4. Torque"): text.index("## 5.")]
    assert "±6 Nm: with the ADM fails, without 0.900 s" in section
    assert ("LTASMC at ±6 Nm drives the tool into the surface, F_n up to 101 N at 0.5 s, then stops: camera: a "
            "feature left the image at 0.62 s") in section
    # the paper's h1 = 13, h2 = 50 against lambda = 5, phi = 10: 15 - 63 = -48 and 50 - 650 = -600
    assert "= -48 ξ̇′₁ -600 ξ′₁" in section
    assert "with h₁ = 5, h₂ = 10" in section and "at ±6 Nm converges in 0.900 s" in section


def test_the_header_says_what_make_studies_costs(doc):
    """Every synthetic run took 1 s: the cost line sums them."""
    text, n = doc
    assert f"**Cost.** The runs below took {n} s of compute in all" in text
