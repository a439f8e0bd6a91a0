"""`ies decompose --fmu`: the graph of an FMU, against the plant's own path and on a foreign FMU.

On `ies.fmu`, the directional derivatives at the start point (`--jacobian`) must give exactly
the graph the plant path builds from its AD Jacobians at the nominal point (same nodes, same
65 edges, the same decomposition); the ModelStructure dependencies are the structural pattern
over every operating point, so they must contain every one of those edges. A foreign FMU
(built here with pythonfmu) must decompose from its ModelStructure alone.
"""
import json
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
VENV_BIN = pathlib.Path(sys.executable).parent
# What an FMU cannot say: which outputs the plant path's graph uses (y1 = P_sl, y2 = t_br).
PLANT_OUTPUTS = "P_sl,t_br"


def decompose(ies_bin, *args):
    proc = subprocess.run([str(ies_bin), "decompose", "--json", *map(str, args)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def named_edges(report, key="edges_full"):
    name = {n["id"]: n["name"] for n in report["nodes"]}
    return {(name[e["from"]], name[e["to"]]) for e in report[key]}


def nodes(report):
    return [(n["id"], n["name"], n["kind"]) for n in report["nodes"]]


@pytest.fixture(scope="module")
def plant_report(ies_bin):
    return decompose(ies_bin)


def test_jacobian_path_equals_plant_path(ies_bin, ies_fmu, plant_report):
    fmu = decompose(ies_bin, "--fmu", ies_fmu, "--jacobian", "--outputs", PLANT_OUTPUTS)
    assert fmu["source"]["kind"] == "fmu"
    assert nodes(fmu) == nodes(plant_report)
    assert named_edges(fmu) == named_edges(plant_report)
    assert len(fmu["edges_full"]) == 65
    # Same time constants (diagonal, from the FMU's derivatives), hence the same split and
    # the same communities (Table 3).
    for key in ["slow_states", "slow_inputs", "fast_inputs", "slow_outputs", "communities"]:
        assert fmu[key] == plant_report[key], key
    assert abs(fmu["modularity"] - plant_report["modularity"]) < 1e-12


def test_structure_path_contains_the_plant_graph(ies_bin, ies_fmu, plant_report):
    fmu = decompose(ies_bin, "--fmu", ies_fmu, "--outputs", PLANT_OUTPUTS)
    assert fmu["source"]["edges_from"] == "model structure"
    assert nodes(fmu) == nodes(plant_report)
    structural, nominal = named_edges(fmu), named_edges(plant_report)
    assert nominal <= structural, sorted(nominal - structural)
    # Entries zero at the nominal point (e.g. the storage's discharge branch) are structural.
    assert len(structural) > len(nominal)


def test_default_roles_of_ies_fmu(ies_bin, ies_fmu):
    fmu = decompose(ies_bin, "--fmu", ies_fmu)
    kinds = {}
    for n in fmu["nodes"]:
        kinds.setdefault(n["kind"], []).append(n["name"])
    assert len(kinds["state"]) == 23
    assert kinds["disturbance"] == ["t_a", "S_ra", "P_d", "Q_o"]
    assert kinds["input"] == ["G_ff", "G_fm", "G_ab", "N_ec", "G_ec", "G_stu", "P_bar"]
    # Every Real output but the 23 states; the integer inputs z are no nodes.
    assert "P_sl" in kinds["output"] and "t_br" not in kinds["output"]
    assert not any(n["name"].startswith("z_") for n in fmu["nodes"])


@pytest.fixture(scope="module")
def foreign_fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("pythonfmu")
    subprocess.run([str(VENV_BIN / "pythonfmu"), "build", "-f",
                    str(HERE.parent / "importer" / "decay_model.py"), "-d", str(out)],
                   check=True, capture_output=True)
    fmu = out / "Decay.fmu"
    assert fmu.is_file()
    return fmu


def test_foreign_fmu_decomposes(ies_bin, foreign_fmu):
    report = decompose(ies_bin, "--fmu", foreign_fmu, "--communities", "0")
    ids = {n["name"]: (n["id"], n["kind"]) for n in report["nodes"]}
    # Real input u, Real output x; the Integer/Boolean inputs and outputs are no nodes.
    assert ids == {"u": ("u1", "input"), "x": ("y1", "output")}
    # pythonfmu declares the output without a dependency list: it depends on every known.
    assert named_edges(report) == {("u", "x")}
    assert report["source"]["time_constants_from"] == "none (every state fast)"
    covered = sorted(i for c in report["communities"] for i in c) + report["isolated"]
    assert sorted(covered) == ["u1", "y1"]


def test_jacobian_needs_the_capability(ies_bin, foreign_fmu):
    proc = subprocess.run([str(ies_bin), "decompose", "--fmu", str(foreign_fmu), "--jacobian"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "building the graph of the FMU" in proc.stderr
    assert "computing directional derivatives" in proc.stderr
    assert "providesDirectionalDerivative" in proc.stderr
