"""`ies decompose` checked with independent tools: networkx's directed modularity and Louvain,
a brute-force enumeration written here, and an exact integer program (scipy's HiGHS MILP)
for the best partition of the plant's fast graph into at most 3 communities."""
import itertools
import json
import random
import subprocess

import networkx as nx
import numpy as np
import pytest
from scipy.optimize import Bounds, LinearConstraint, milp

TABLE_3 = {
    frozenset(["x1", "x2", "x3", "x4", "x5", "x16", "x18", "u1", "u7"]),
    frozenset(["x6", "x7", "x8", "x9", "x15", "x22", "u2"]),
    frozenset(["x10", "x11", "x12", "x13", "x14", "u4"]),
}


def run_decompose(ies_bin, *args):
    out = subprocess.run(
        [ies_bin, "decompose", "--json", *args], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def plant(ies_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("decompose")
    report = run_decompose(ies_bin, "--out", str(out), "--seed", "3")
    return report, out


def digraph(node_ids, edges):
    g = nx.DiGraph()
    g.add_nodes_from(node_ids)
    g.add_edges_from((e["from"], e["to"]) for e in edges)
    return g


def partition(result_communities, isolated):
    return [set(c) for c in result_communities] + [{i} for i in isolated]


def test_modularity_equals_networkx(plant):
    report, _ = plant
    ids = [n["id"] for n in report["nodes"]]
    fast = digraph(ids, report["edges"])
    assert fast.number_of_edges() == 50
    ours = report["modularity"]
    theirs = nx.community.modularity(fast, partition(report["communities"], report["isolated"]))
    assert abs(ours - theirs) < 1e-12
    full = digraph(ids, report["edges_full"])
    assert full.number_of_edges() == 65
    hf = report["horizontal_first"]["result"]
    theirs = nx.community.modularity(full, partition(hf["communities"], hf["isolated"]))
    assert abs(hf["modularity"] - theirs) < 1e-12


def test_exports_are_consistent(plant):
    report, out = plant
    graph = json.loads((out / "graph.json").read_text())
    assert {(e["from"], e["to"]) for e in graph["edges"]} == {
        (e["from"], e["to"]) for e in report["edges_full"]
    }
    csv_edges = (out / "fast_edges.csv").read_text().splitlines()
    assert csv_edges[0] == "from,to" and len(csv_edges) == 1 + 50
    assert (out / "nodes.csv").read_text().splitlines()[0] == "index,id,name,kind"
    dot = (out / "graph.dot").read_text()
    assert dot.startswith("digraph") and dot.count("->") == 65
    svg = (out / "adjacency.svg").read_text()
    assert svg.lstrip().startswith("<svg") and svg.count("<rect") >= 65


def test_paper_section_3_2_and_table_3(plant):
    report, _ = plant
    assert report["slow_states"] == ["x17", "x19", "x20", "x21", "x23"]
    assert report["slow_inputs"] == ["u3", "u5", "u6"]
    assert report["fast_inputs"] == ["u1", "u2", "u4", "u7"]
    assert report["slow_outputs"] == ["y2"] and report["fast_outputs"] == ["y1"]
    assert report["epsilon"] == pytest.approx(26 / 12652, rel=0.01)
    groups = {
        frozenset(s["states"] + s["inputs"]) for s in report["subsystems"] if s["scale"] == "fast"
    }
    assert groups == TABLE_3


def test_louvain_no_better_than_step_2_2(plant):
    """networkx's Louvain (directed modularity) over many seeds does not beat our Step 2.2."""
    report, _ = plant
    fast = digraph([n["id"] for n in report["nodes"]], report["edges"])
    best = max(
        nx.community.modularity(fast, nx.community.louvain_communities(fast, seed=s))
        for s in range(100)
    )
    assert report["horizontal"]["step_2_2_modularity"] >= best - 1e-9


def exact_best_with_at_most(g, k):
    """Maximum directed modularity with at most k communities: assignment MILP, products
    linearized (z <= y for positive weights, z >= y_i + y_j - 1 for negative ones)."""
    nodes = [v for v in g.nodes if g.degree(v) > 0]
    n, m = len(nodes), g.number_of_edges()
    idx = {v: i for i, v in enumerate(nodes)}
    a = np.zeros((n, n))
    for u, v in g.edges:
        a[idx[u], idx[v]] = 1.0
    kout, kin = a.sum(axis=1), a.sum(axis=0)
    b = a / m - np.outer(kout, kin) / m**2
    s = b + b.T
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if abs(s[i, j]) > 0]
    ny, nz = n * k, len(pairs) * k
    y = lambda i, c: i * k + c  # noqa: E731
    z = lambda p, c: ny + p * k + c  # noqa: E731
    cost = np.zeros(ny + nz)
    rows, lo, hi = [], [], []

    def row(coefs, lb, ub):
        r = np.zeros(ny + nz)
        for col, val in coefs:
            r[col] = val
        rows.append(r), lo.append(lb), hi.append(ub)

    for i in range(n):
        row([(y(i, c), 1.0) for c in range(k)], 1, 1)
    upper = np.ones(ny + nz)
    for i in range(min(n, k)):
        upper[[y(i, c) for c in range(i + 1, k)]] = 0  # symmetry: node i in communities <= i
    for p, (i, j) in enumerate(pairs):
        for c in range(k):
            cost[z(p, c)] = -s[i, j]
            if s[i, j] > 0:
                row([(z(p, c), 1.0), (y(i, c), -1.0)], -np.inf, 0)
                row([(z(p, c), 1.0), (y(j, c), -1.0)], -np.inf, 0)
            else:
                row([(z(p, c), 1.0), (y(i, c), -1.0), (y(j, c), -1.0)], -1, np.inf)
    res = milp(
        cost,
        constraints=LinearConstraint(np.array(rows), lo, hi),
        integrality=np.ones(ny + nz),
        bounds=Bounds(0, upper),
        options={"time_limit": 240},
    )
    assert res.status == 0, res.message
    return -res.fun + np.trace(b)


def test_plant_optimum_with_three_communities_is_exact(plant):
    report, _ = plant
    fast = digraph([n["id"] for n in report["nodes"]], report["edges"])
    assert report["modularity"] == pytest.approx(exact_best_with_at_most(fast, 3), abs=1e-9)


def brute_force(g, cap):
    nodes = list(g.nodes)
    best = -1.0
    for rgs in itertools.product(range(cap), repeat=len(nodes) - 1):
        labels = (0,) + rgs
        groups = {}
        for v, lab in zip(nodes, labels):
            groups.setdefault(lab, set()).add(v)
        best = max(best, nx.community.modularity(g, list(groups.values())))
    return best


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_small_graph_files_match_brute_force(ies_bin, tmp_path, seed):
    rng = random.Random(seed)
    n = 7
    ids = [f"x{i + 1}" for i in range(n)]
    edges = [(a, b) for a in ids for b in ids if a != b and rng.random() < 0.3]
    g = nx.DiGraph()
    g.add_nodes_from(ids)
    g.add_edges_from(edges)
    g.remove_nodes_from([v for v in list(g.nodes) if g.degree(v) == 0])
    path = tmp_path / "g.json"
    path.write_text(json.dumps({
        "nodes": [{"id": v} for v in g.nodes],
        "edges": [{"from": a, "to": b} for a, b in g.edges],
    }))
    for cap in (2, 3):
        report = run_decompose(ies_bin, "--graph", str(path), "--communities", str(cap))
        assert report["modularity"] == pytest.approx(brute_force(g, cap), abs=1e-12)
        assert len(report["communities"]) <= cap


@pytest.mark.parametrize("tau", ['"abc"', "true", "[1]", '{"s": 2}'])
def test_graph_file_tau_that_is_no_number_is_an_error(ies_bin, tmp_path, tau):
    path = tmp_path / "g.json"
    # The bad value stands on line 3: the message names the file, that line and the value.
    path.write_text('{"nodes": [\n  {"id": "x1", "tau": 2.0},\n  {"id": "x2", "tau": %s},\n'
                    '  {"id": "u1"}],\n "edges": [{"from": "u1", "to": "x1"},'
                    ' {"from": "x1", "to": "x2"}]}' % tau)
    proc = subprocess.run([str(ies_bin), "decompose", "--graph", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert proc.stdout == ""
    assert str(path) in proc.stderr, proc.stderr
    assert "at line 3 column" in proc.stderr, proc.stderr
    assert 'node "x2"' in proc.stderr and '"tau"' in proc.stderr, proc.stderr
    assert json.dumps(json.loads(tau), separators=(",", ":")) in proc.stderr, proc.stderr


def test_graph_file_tau_null_and_numbers_are_read(ies_bin, tmp_path):
    path = tmp_path / "g.json"
    nodes = [{"id": "x1", "tau": 100.0}, {"id": "x2", "tau": None}, {"id": "x3", "tau": 1.0},
             {"id": "x4", "tau": 1.2}, {"id": "u1"}]
    edges = [("u1", "x1"), ("x1", "x2"), ("x2", "x3"), ("x3", "x4"), ("x4", "x3")]
    path.write_text(json.dumps({"nodes": nodes,
                                "edges": [{"from": a, "to": b} for a, b in edges]}))
    report = run_decompose(ies_bin, "--graph", str(path))
    # The integrator x2 (null) and the slow x1 are slow states; x3, x4 stay fast.
    assert sorted(report["slow_states"]) == ["x1", "x2"], report["slow_states"]
