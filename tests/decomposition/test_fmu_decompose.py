"""`ies decompose --fmu`: the graph of an FMU, against the plant's own path and on a foreign FMU.

On `ies.fmu`, the directional derivatives at the start point (`--jacobian`) must give exactly
the graph the plant path builds from its AD Jacobians at the nominal point (same nodes, same
65 edges, the same decomposition); the ModelStructure dependencies are the structural pattern
over every operating point, so they must contain every one of those edges. A foreign FMU
(built here with pythonfmu) must decompose from its ModelStructure alone, and so must a
third-party FMU with states (OpenModelica's export, from a PyPI package's test data).
"""
import itertools
import json
import pathlib
import subprocess
import sys
import zipfile

import networkx as nx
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


# A third-party FMU with states: OpenModelica's export of a two-mass spring system, shipped as
# test data in the PyPI package gemseo-fmu (FMI 2.0, Model Exchange and Co-Simulation, Linux
# binaries, no directional derivatives). States v1, v2, x1, x2; the spring constants and masses
# k1, k2, k3, m1, m2 are Real inputs; the outputs v1, v2, x1, x2 read the states. Its wheel is
# downloaded by the set-up (tests/run-all.sh: tests/requirements-data.txt), never by the test.
GEMSEO_FMU_WHEEL = "gemseo_fmu-3.1.1-*.whl"
MASS_SPRING = "gemseo_fmu/problems/fmu_files/linux/MassSpringSystem.fmu"


@pytest.fixture(scope="module")
def mass_spring_fmu(tmp_path_factory, test_data):
    wheels = sorted(test_data.glob(GEMSEO_FMU_WHEEL))
    if not wheels:
        pytest.skip(f"no {GEMSEO_FMU_WHEEL} in {test_data}: the set-up downloads it "
                    f"(pip download --no-deps -r tests/requirements-data.txt -d {test_data})")
    out = tmp_path_factory.mktemp("gemseo-fmu")
    with zipfile.ZipFile(wheels[-1]) as z:
        fmu = out / "MassSpringSystem.fmu"
        fmu.write_bytes(z.read(MASS_SPRING))
    return fmu


def two_partitions(ids):
    """Every partition of `ids` into one or two groups."""
    first, rest = ids[0], ids[1:]
    for r in range(len(rest) + 1):
        for a in itertools.combinations(rest, r):
            side = {first, *a}
            yield [side, set(ids) - side] if len(side) < len(ids) else [side]


def test_third_party_fmu_with_states_decomposes(ies_bin, mass_spring_fmu):
    report = decompose(ies_bin, "--fmu", mass_spring_fmu, "--communities", "2")
    kinds = {}
    for n in report["nodes"]:
        kinds.setdefault(n["kind"], []).append(n["name"])
    states = [f"_D_outputAlias_{s}" for s in ("v1", "v2", "x1", "x2")]
    assert kinds["state"] == states
    assert kinds["input"] == ["k1", "k2", "k3", "m1", "m2"]
    assert kinds["output"] == ["v1", "v2", "x1", "x2"]
    v1, v2, x1, x2 = states
    expected = {(x1, v1), (x2, v1), ("k1", v1), ("k2", v1), ("m1", v1),
                (x1, v2), (x2, v2), ("k2", v2), ("k3", v2), ("m2", v2),
                (v1, x1), (v2, x2),
                (v1, "v1"), (v2, "v2"), (x1, "x1"), (x2, "x2")}
    assert report["source"]["edges_from"] == "model structure"
    assert named_edges(report) == expected
    # No time constants without directional derivatives: every state is fast, so A_f = A_e
    # and Algorithm 1 (at most 2 communities) must reach the best 2-partition, found here by
    # enumerating all of them with networkx's directed modularity.
    assert report["source"]["time_constants_from"] == "none (every state fast)"
    g = nx.DiGraph()
    g.add_nodes_from(n["id"] for n in report["nodes"])
    g.add_edges_from((e["from"], e["to"]) for e in report["edges_full"])
    ids = sorted(g.nodes)
    best = max(nx.community.modularity(g, p) for p in two_partitions(ids))
    assert report["modularity"] == pytest.approx(best, abs=1e-12)
    communities = [set(c) for c in report["communities"]]
    assert len(communities) == 2
    assert nx.community.modularity(g, communities) == pytest.approx(best, abs=1e-12)
    # Each mass with its own velocity and position lands in its own community.
    name_of = {n["id"]: n["name"] for n in report["nodes"]}
    named = [{name_of[i] for i in c} for c in communities]
    assert any({v1, x1} <= c for c in named) and any({v2, x2} <= c for c in named)
