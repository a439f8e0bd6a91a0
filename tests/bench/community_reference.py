"""Reference community detection for `ies decompose --bench`: one method on one exported graph.

    python community_reference.py --edges FILE --nodes N --method networkx|leidenalg \
        --labels OUT [--seed S]

FILE holds one directed edge `from to` (0-based node indices) per line. Methods, both on the
directed graph with the directed (Leicht-Newman) modularity:
  networkx   networkx.community.louvain_communities on a DiGraph
  leidenalg  leidenalg.find_partition(..., ModularityVertexPartition) on a directed igraph Graph
Writes one community label per node (line i = node i) to OUT and prints one JSON object:
{"seconds": time of the community call only, "peak_rss_mb": peak RSS of this process,
 "communities": count}. The caller computes modularity and NMI on the labels itself, so every
method is scored by the same code.
"""
import argparse
import json
import resource
import sys
import time

import numpy as np


def read_edges(path):
    with open(path) as f:
        flat = np.fromstring(f.read(), dtype=np.int64, sep=" ")
    if flat.size % 2:
        sys.exit(f"{path}: odd number of node indices")
    return flat.reshape(-1, 2)


def run_networkx(n, edges, seed):
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_edges_from(map(tuple, edges.tolist()))
    start = time.perf_counter()
    communities = nx.community.louvain_communities(g, seed=seed)
    seconds = time.perf_counter() - start
    labels = np.empty(n, dtype=np.int64)
    for c, members in enumerate(communities):
        labels[list(members)] = c
    return labels, seconds


def run_leidenalg(n, edges, seed):
    import igraph as ig
    import leidenalg as la

    g = ig.Graph(n=n, edges=edges, directed=True)
    start = time.perf_counter()
    partition = la.find_partition(g, la.ModularityVertexPartition, seed=seed)
    seconds = time.perf_counter() - start
    return np.asarray(partition.membership, dtype=np.int64), seconds


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--edges", required=True)
    p.add_argument("--nodes", type=int, required=True)
    p.add_argument("--method", choices=["networkx", "leidenalg"], required=True)
    p.add_argument("--labels", required=True)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    edges = read_edges(a.edges)
    run = {"networkx": run_networkx, "leidenalg": run_leidenalg}[a.method]
    labels, seconds = run(a.nodes, edges, a.seed)
    np.savetxt(a.labels, labels, fmt="%d")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({
        "seconds": seconds,
        "peak_rss_mb": peak,
        "communities": int(labels.max()) + 1 if labels.size else 0,
    }))


if __name__ == "__main__":
    main()
