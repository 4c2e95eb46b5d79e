"""The FMI cross-check tree of ``scara fmu --cross-check DIR``.

What is checked: ``fmpy.cross_check.validate_vendor_repo.validate_repo`` finds no problem
in it and counts every FMU; each FMU, simulated by fmpy from its ``_in.csv`` and
``_ref.opt`` as a cross-check importer would, passes the cross-check's band rule
(``fmpy.cross_check.validate_result``) against its ``_ref.csv``, and in fact agrees with
it to rounding (the reference is the FMU's own code driven the way fmpy drives it); a
result moved off the reference fails the band rule.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check import validate_result
from fmpy.cross_check.validate_vendor_repo import read_csv, validate_repo
from fmpy.util import read_ref_opt_file

from conftest import ROOT

CS_MODELS = ("ScaraPlant", "ScaraController", "ScaraReference", "ScaraClosedLoop")


@pytest.fixture(scope="session")
def tree(tmp_path_factory) -> pathlib.Path:
    given = os.environ.get("SCARA_CROSS_CHECK_DIR")
    if given:
        return pathlib.Path(given)
    out = tmp_path_factory.mktemp("cross_check")
    subprocess.run(["cargo", "build", "--release", "-q", "--workspace"], cwd=ROOT, check=True)
    subprocess.run([str(ROOT / "target/release/scara"), "fmu", "--cross-check", str(out)],
                   check=True, stdout=subprocess.DEVNULL)
    return out


def model_dirs(tree, fmi_type):
    return sorted(p.parent for p in (tree / "fmus" / "2.0" / fmi_type).glob("*/scara/*/*/*.fmu"))


ME_MODELS = ("ScaraPlant",)


def test_validate_repo_finds_no_problem(tree):
    fmus, results, problems = validate_repo(str(tree))
    assert problems == []
    assert fmus == len(CS_MODELS) + len(ME_MODELS) and results == 0
    assert sorted(d.name for d in model_dirs(tree, "cs")) == sorted(CS_MODELS)
    assert sorted(d.name for d in model_dirs(tree, "me")) == sorted(ME_MODELS)
    assert (tree / "README.md").is_file()


@pytest.mark.parametrize("model", ME_MODELS)
def test_model_exchange_with_cvode_is_inside_the_band(tree, model):
    # fmpy's CVode at the tree's RelTol, inputs from _in.csv (interpolated linearly, where
    # the reference held them over each step): inside the cross-check band, and close.
    (d,) = [p for p in model_dirs(tree, "me") if p.name == model]
    opt = read_ref_opt_file(str(d / f"{model}_ref.opt"))
    inputs = read_csv(str(d / f"{model}_in.csv"))
    reference = read_csv(str(d / f"{model}_ref.csv"))
    result = simulate_fmu(str(d / f"{model}.fmu"), fmi_type="ModelExchange", solver="CVode",
                          start_time=opt["StartTime"], stop_time=opt["StopTime"],
                          step_size=opt["StepSize"], output_interval=opt["StepSize"],
                          relative_tolerance=opt["RelTol"], input=inputs,
                          output=list(reference.dtype.names[1:]))
    problem = validate_result(result=result, reference=reference, t_start=opt["StartTime"],
                              t_stop=opt["StopTime"])
    assert problem is None, problem
    for name in reference.dtype.names[1:]:
        ref = np.interp(result["time"], reference["time"], reference[name])
        err = np.max(np.abs(result[name] - ref))
        # Held against interpolated torques over 1 ms steps: a few 1e-4 of the range.
        assert err <= 2e-3 * max(1.0, np.ptp(reference[name])), f"{name}: {err:.3e}"



@pytest.mark.parametrize("model", CS_MODELS)
def test_fmpy_from_the_inputs_and_options_reproduces_the_reference(tree, model):
    (d,) = [p for p in model_dirs(tree, "cs") if p.name == model]
    opt = read_ref_opt_file(str(d / f"{model}_ref.opt"))
    in_csv = d / f"{model}_in.csv"
    inputs = read_csv(str(in_csv)) if in_csv.is_file() else None
    reference = read_csv(str(d / f"{model}_ref.csv"))
    result = simulate_fmu(str(d / f"{model}.fmu"), start_time=opt["StartTime"],
                          stop_time=opt["StopTime"], step_size=opt["StepSize"],
                          output_interval=opt["StepSize"], relative_tolerance=opt["RelTol"],
                          input=inputs, output=list(reference.dtype.names[1:]))
    problem = validate_result(result=result, reference=reference, t_start=opt["StartTime"],
                              t_stop=opt["StopTime"])
    assert problem is None, problem
    assert len(result) == len(reference)
    for name in reference.dtype.names[1:]:
        err = np.max(np.abs(result[name] - reference[name]))
        assert err <= 1e-12 * max(1.0, np.max(np.abs(reference[name]))), f"{name}: {err:.3e}"
    # The band rule does catch a wrong result: one signal moved by half its range.
    moved = result.copy()
    name = reference.dtype.names[1]
    span = np.ptp(reference[name]) or 1.0
    moved[name] = moved[name] + 0.5 * span
    assert validate_result(result=moved, reference=reference, t_start=opt["StartTime"],
                           t_stop=opt["StopTime"]) is not None
