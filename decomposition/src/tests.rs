//! Tests of the decomposition against independent references: the spec's hand-written nominal
//! Jacobian pattern (testdata/plant_nominal_jacobian.txt, from plant-model.md section 6.2), a
//! brute-force enumeration written here independently of the library's, the paper's
//! published results (section 3.2, Table 3), and the real plant's AD Jacobians.

use std::collections::BTreeSet;

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::community::{algorithm1, exhaustive_partition, Algorithm1Params};
use super::csr::WGraph;
use super::graph::{
    graph_from_jacobians, Edge, Graph, JacobianBlocks, Node, NodeKind, SparsityRule, VariableNames,
};
use super::modularity::{modularity, modularity_eq6};
use super::pipeline::{decompose, DecompositionParams};
use super::plant::{plant_system, plant_variable_names};
use super::search::{SearchState, SymGraph};
use super::vertical::{vertical_split, VerticalParams};

const FIXTURE: &str = include_str!("testdata/plant_nominal_jacobian.txt");

fn names_plain(nx: usize, nu: usize, nw: usize, ny: usize) -> VariableNames {
    let mk = |p: &str, n: usize| (1..=n).map(|k| format!("{p}{k}")).collect();
    VariableNames {
        states: mk("x", nx),
        inputs: mk("u", nu),
        disturbances: mk("w", nw),
        outputs: mk("y", ny),
    }
}

/// The spec's nominal Jacobian entries as blocks (entries the spec does not list are zero).
fn fixture_jacobians() -> JacobianBlocks {
    let (nx, nu, nw, ny) = (23, 7, 4, 2);
    let ng = nu + nw;
    let mut j = JacobianBlocks {
        a: DMatrix::zeros(nx, nx),
        b: DMatrix::zeros(nx, ng),
        c: DMatrix::zeros(ny, nx),
        d: DMatrix::zeros(ny, ng),
    };
    let col = |id: &str| -> usize {
        let k: usize = id[1..].parse().unwrap();
        match &id[..1] {
            "x" => k - 1,
            "u" => nx + k - 1,
            "w" => nx + nu + k - 1,
            other => panic!("bad column {other}"),
        }
    };
    for line in FIXTURE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let p: Vec<&str> = line.split_whitespace().collect();
        let (from, to, v) = (p[0], p[1], p[2].parse::<f64>().unwrap());
        let c = col(from);
        let r: usize = to[1..].parse::<usize>().unwrap() - 1;
        match (&to[..1], c < nx) {
            ("x", true) => j.a[(r, c)] = v,
            ("x", false) => j.b[(r, c - nx)] = v,
            ("y", true) => j.c[(r, c)] = v,
            ("y", false) => j.d[(r, c - nx)] = v,
            _ => panic!("bad row {to}"),
        }
    }
    j
}

fn fixture_graph() -> Graph {
    let j = fixture_jacobians();
    // All columns scaled by one: the listed entries are all far above 1e-6 of their rows.
    graph_from_jacobians(
        &names_plain(23, 7, 4, 2),
        7,
        &j,
        &SparsityRule::new(vec![1.0; 34]),
    )
    .unwrap()
}

fn edge_ids(g: &Graph) -> BTreeSet<(String, String)> {
    g.edges()
        .iter()
        .map(|e| (g.nodes()[e.from].id.clone(), g.nodes()[e.to].id.clone()))
        .collect()
}

fn fixture_edge_ids() -> BTreeSet<(String, String)> {
    FIXTURE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let p: Vec<&str> = l.split_whitespace().collect();
            (p[0].to_string(), p[1].to_string())
        })
        .filter(|(a, b)| a != b)
        .collect()
}

fn ids(g: &Graph, nodes: &[usize]) -> Vec<String> {
    nodes.iter().map(|&i| g.nodes()[i].id.clone()).collect()
}

fn set(items: &[&str]) -> BTreeSet<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// Table 3 of the paper (states and inputs of the fast subsystems 1, 2, 3).
fn table3() -> BTreeSet<BTreeSet<String>> {
    [
        set(&["x1", "x2", "x3", "x4", "x5", "x16", "x18", "u1", "u7"]),
        set(&["x6", "x7", "x8", "x9", "x15", "x22", "u2"]),
        set(&["x10", "x11", "x12", "x13", "x14", "u4"]),
    ]
    .into_iter()
    .collect()
}

fn random_graph(rng: &mut ChaCha8Rng, n: usize, p: f64) -> Graph {
    let nodes = (0..n)
        .map(|i| Node {
            id: format!("x{}", i + 1),
            name: format!("n{i}"),
            kind: NodeKind::State,
        })
        .collect();
    let mut edges = Vec::new();
    for a in 0..n {
        for b in 0..n {
            if a != b && rng.random::<f64>() < p {
                edges.push(Edge { from: a, to: b });
            }
        }
    }
    Graph::new(nodes, edges).unwrap()
}

/// Independent brute force: every set partition by restricted-growth strings, modularity
/// by the double sum of eq. 6.
fn brute_force(g: &Graph, cap: Option<usize>) -> f64 {
    let members: Vec<usize> = (0..g.node_count())
        .filter(|i| !g.isolated().contains(i))
        .collect();
    let k = members.len();
    let cap = cap.unwrap_or(k).max(1);
    let mut rgs = vec![0usize; k];
    let mut best = f64::NEG_INFINITY;
    loop {
        let groups = rgs.iter().copied().max().map_or(0, |m| m + 1);
        if groups <= cap {
            let mut labels: Vec<usize> = (100..100 + g.node_count()).collect();
            for (pos, &i) in members.iter().enumerate() {
                labels[i] = rgs[pos];
            }
            best = best.max(modularity_eq6(g, &labels));
        }
        // Next restricted-growth string.
        let mut i = k;
        loop {
            if i <= 1 {
                return if best.is_finite() { best } else { 0.0 };
            }
            i -= 1;
            let max_prefix = rgs[..i].iter().copied().max().unwrap_or(0);
            if rgs[i] <= max_prefix {
                rgs[i] += 1;
                for r in rgs.iter_mut().skip(i + 1) {
                    *r = 0;
                }
                break;
            }
        }
    }
}

#[test]
fn fixture_graph_has_the_specs_65_edges_and_50_in_a_f() {
    let g = fixture_graph();
    assert_eq!(g.node_count(), 36);
    assert_eq!(g.edge_count(), 65);
    assert_eq!(edge_ids(&g), fixture_edge_ids());
    let a = g.adjacency_matrix();
    // a_ij = 1 for an edge j -> i, e.g. u3 -> x23 (the paper's example in section 3.1).
    assert_eq!(a[(22, g.find("u3").unwrap())], 1);
    assert_eq!(a[(g.find("u3").unwrap(), 22)], 0);
    assert!((0..36).all(|i| a[(i, i)] == 0));
    let tau: Vec<Option<f64>> =
        plant_model::analysis::diagonal_time_constants(&fixture_jacobians().a);
    let v = vertical_split(&g, &tau, &VerticalParams::default()).unwrap();
    let af = v.fast_graph(&g);
    assert_eq!(af.edge_count(), 50);
    assert_eq!(
        ids(&af, &af.isolated()),
        ["x17", "x19", "x20", "x21", "w4", "y2"]
    );
}

#[test]
fn sparsity_rule_threshold_scaling_and_exact_zeros() {
    let names = names_plain(2, 1, 0, 1);
    let j = JacobianBlocks {
        a: DMatrix::from_row_slice(2, 2, &[-1.0, 1e-9, 0.0, -2.0]),
        b: DMatrix::from_row_slice(2, 1, &[0.5, 0.0]),
        c: DMatrix::from_row_slice(1, 2, &[0.0, 3.0]),
        d: DMatrix::from_row_slice(1, 1, &[0.0]),
    };
    // Unscaled: 1e-9 is below 1e-6 of the row maximum 1.0: no edge x2 -> x1.
    let g = graph_from_jacobians(&names, 1, &j, &SparsityRule::new(vec![1.0; 3])).unwrap();
    assert_eq!(
        edge_ids(&g),
        [("u1", "x1"), ("x2", "y1")]
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    );
    // Scaling x2's column by 1e4 lifts it above the threshold.
    let g = graph_from_jacobians(&names, 1, &j, &SparsityRule::new(vec![1.0, 1e4, 1.0])).unwrap();
    assert!(g.has_edge(1, 0));
    // Exact zeros stay zeros whatever the scale; self-loops never appear.
    assert!(!g.has_edge(0, 1) && !g.has_edge(0, 0));
    // Bad shapes and scales are errors, not panics.
    assert!(graph_from_jacobians(&names, 1, &j, &SparsityRule::new(vec![1.0; 2])).is_err());
    assert!(graph_from_jacobians(&names, 1, &j, &SparsityRule::new(vec![1.0, 0.0, 1.0])).is_err());
}

#[test]
fn three_modularity_computations_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for trial in 0..40 {
        let n = 3 + trial % 20;
        let g = random_graph(&mut rng, n, 0.25);
        let labels: Vec<usize> = (0..n).map(|_| rng.random_range(0..4)).collect();
        let direct = modularity_eq6(&g, &labels);
        assert!((direct - modularity(&g, &labels)).abs() < 1e-12);
        // Incremental: a random sequence of moves from the all-singletons start.
        let all: Vec<usize> = (0..n).collect();
        let wg = WGraph::from_graph(&g, &all);
        let sg = SymGraph::from_directed(&wg);
        let mut st = SearchState::new(&sg, all.iter().map(|&l| l as u32).collect());
        let mut value = st.value();
        assert!((value - modularity_eq6(&g, &all)).abs() < 1e-12);
        for _ in 0..3 * n {
            let i = rng.random_range(0..n);
            let c = rng.random_range(0..n);
            value += st.move_node(i, c);
            let labels: Vec<usize> = st.labels().iter().map(|&l| l as usize).collect();
            let exact = modularity_eq6(&g, &labels);
            assert!((st.value() - exact).abs() < 1e-12, "trial {trial}");
            assert!((value - exact).abs() < 1e-12, "trial {trial}: deltas drift");
        }
    }
}

#[test]
fn modularity_is_invariant_under_relabelling() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let n = 12;
        let g = random_graph(&mut rng, n, 0.2);
        let labels: Vec<usize> = (0..n).map(|_| rng.random_range(0..3)).collect();
        let mut perm: Vec<usize> = (0..n).collect();
        rand::seq::SliceRandom::shuffle(perm.as_mut_slice(), &mut rng);
        let nodes = (0..n)
            .map(|k| g.nodes()[perm.iter().position(|&p| p == k).unwrap()].clone())
            .collect();
        let edges = g.edges().iter().map(|e| Edge {
            from: perm[e.from],
            to: perm[e.to],
        });
        let h = Graph::new(nodes, edges).unwrap();
        let mut hl = vec![0; n];
        for i in 0..n {
            hl[perm[i]] = labels[i] + 10; // community tags renamed too
        }
        assert!((modularity(&g, &labels) - modularity(&h, &hl)).abs() < 1e-12);
        // And Algorithm 1 finds the same optimum value on the relabelled graph.
        let p = Algorithm1Params {
            max_communities: Some(3),
            ..Algorithm1Params::default()
        };
        let a = algorithm1(&g, &p).unwrap().modularity;
        let b = algorithm1(&h, &p).unwrap().modularity;
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn algorithm1_matches_brute_force_on_small_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut checked = 0;
    for trial in 0..60 {
        let n = 4 + trial % 6; // 4..=9 nodes
        let p = [0.15, 0.25, 0.4][trial % 3];
        let g = random_graph(&mut rng, n, p);
        for cap in [None, Some(2), Some(3)] {
            let params = Algorithm1Params {
                max_communities: cap,
                seed: trial as u64,
                ..Algorithm1Params::default()
            };
            let r = algorithm1(&g, &params).unwrap();
            let reference = brute_force(&g, cap);
            assert!(
                (r.modularity - reference).abs() < 1e-12,
                "trial {trial} n {n} cap {cap:?}: {} vs brute force {reference}",
                r.modularity
            );
            // The library's own enumeration agrees too.
            let e = exhaustive_partition(&g, cap).unwrap();
            assert!((e.modularity - reference).abs() < 1e-12);
            if let Some(c) = cap {
                assert!(r.communities.len() <= c);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 180);
}

#[test]
fn partition_covers_every_node_once_and_seed_determines_result() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..10 {
        let g = random_graph(&mut rng, 40, 0.06);
        let params = Algorithm1Params {
            max_communities: Some(4),
            seed: 99,
            ..Algorithm1Params::default()
        };
        let r = algorithm1(&g, &params).unwrap();
        let mut seen = vec![0; g.node_count()];
        for c in &r.communities {
            for &i in c {
                seen[i] += 1;
            }
        }
        for &i in &r.isolated {
            seen[i] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert!(r.communities.len() <= 4);
        assert!((modularity(&g, &r.labels(g.node_count())) - r.modularity).abs() < 1e-12);
        assert_eq!(algorithm1(&g, &params).unwrap(), r);
    }
}

#[test]
fn graph_files_round_trip() {
    let g = fixture_graph();
    let edges: String = g
        .edges()
        .iter()
        .map(|e| format!("{} {}\n", g.nodes()[e.from].id, g.nodes()[e.to].id))
        .collect();
    let h = Graph::from_edge_list(&format!("# comment\n{edges}")).unwrap();
    assert_eq!(edge_ids(&h), edge_ids(&g));
    let json = serde_json::json!({
        "nodes": g.nodes(),
        "edges": g.edges().iter().map(|e| serde_json::json!({"from": g.nodes()[e.from].id, "to": g.nodes()[e.to].id})).collect::<Vec<_>>(),
    });
    let k = Graph::from_json_str(&json.to_string()).unwrap();
    assert_eq!(k, g);
    assert!(
        Graph::from_json_str(r#"{"nodes":[{"id":"a"}],"edges":[{"from":"a","to":"b"}]}"#).is_err()
    );
    assert!(Graph::from_edge_list("a\n").is_err());
}

fn check_paper_decomposition(graph: Graph, tau: &[Option<f64>]) -> super::Decomposition {
    let params = DecompositionParams {
        community: Algorithm1Params {
            max_communities: Some(3),
            ..Algorithm1Params::default()
        },
        ..DecompositionParams::default()
    };
    let d = decompose(graph, tau, &params).unwrap();
    let g = &d.graph;
    let v = &d.vertical;
    // Section 3.2.
    assert_eq!(ids(g, &v.slow_states), ["x17", "x19", "x20", "x21", "x23"]);
    assert_eq!(ids(g, &v.slow_inputs), ["u3", "u5", "u6"]);
    assert_eq!(ids(g, &v.fast_inputs), ["u1", "u2", "u4", "u7"]);
    assert_eq!(ids(g, &v.slow_outputs), ["y2"]);
    assert_eq!(ids(g, &v.fast_outputs), ["y1"]);
    assert_eq!(g.nodes()[v.tau_fast.unwrap().0].id, "x5");
    assert_eq!(g.nodes()[v.tau_slow.unwrap().0].id, "x23");
    let eps = v.epsilon.unwrap();
    assert!((eps - 0.00206).abs() < 0.000005, "epsilon {eps}");
    // Table 3, and the spec's exact optimum with at most 3 communities (section 6.3).
    let groups: BTreeSet<BTreeSet<String>> = d
        .fast_groups()
        .into_iter()
        .map(|v| v.into_iter().collect())
        .collect();
    assert_eq!(groups, table3());
    assert!(
        (d.horizontal.modularity - 0.4812).abs() < 5e-5,
        "M = {}",
        d.horizontal.modularity
    );
    assert!((d.horizontal.unconstrained_modularity - 0.5116).abs() < 5e-5);
    d
}

#[test]
fn fixture_reproduces_section_3_2_and_table_3() {
    let g = fixture_graph();
    let tau = plant_model::analysis::diagonal_time_constants(&fixture_jacobians().a);
    check_paper_decomposition(g, &tau);
}

#[test]
fn plant_graph_equals_the_specs_nominal_pattern() {
    let sys = plant_system(&plant_model::Plant::default(), None).unwrap();
    assert_eq!(edge_ids(&sys.graph), fixture_edge_ids());
    assert_eq!(
        sys.graph
            .nodes()
            .iter()
            .map(|n| n.name.clone())
            .collect::<Vec<_>>(),
        plant_variable_names()
            .nodes()
            .into_iter()
            .map(|n| n.name)
            .collect::<Vec<_>>()
    );
}

#[test]
fn plant_reproduces_the_papers_decomposition_for_every_seed() {
    let sys = plant_system(&plant_model::Plant::default(), None).unwrap();
    let d = check_paper_decomposition(sys.graph.clone(), &sys.tau_diagonal);
    // Eq. 9 coupling variables (with y1 shared, Remark 1).
    let f = d.fast_subsystems();
    let by_state = |x: &str| {
        f.iter()
            .find(|s| d.ids(&s.states).contains(&x.to_string()))
            .unwrap()
    };
    let (f1, f2, f3) = (by_state("x1"), by_state("x6"), by_state("x10"));
    assert_eq!(d.ids(&f1.coupled_inputs), ["u3", "u4", "u5", "u6"]);
    assert_eq!(d.ids(&f3.coupled_inputs), ["u3", "u5", "u6"]);
    assert!(d.ids(&f2.coupled_states).contains(&"x23".to_string()));
    assert!(!d
        .ids(&f1.coupled_states)
        .iter()
        .chain(&d.ids(&f3.coupled_states))
        .any(|x| ["x17", "x19", "x20", "x21", "x23"].contains(&x.as_str())));
    // Every seed gives Table 3.
    let af = d.fast_graph.clone();
    let start = std::time::Instant::now();
    for seed in 0..200 {
        let params = Algorithm1Params {
            max_communities: Some(3),
            seed,
            ..Algorithm1Params::default()
        };
        let r = algorithm1(&af, &params).unwrap();
        // (Step 2.2 alone, reported as `unconstrained_*`, may stop at a worse local optimum
        // for some orders; the end result may not.)
        assert_eq!(r.communities, d.horizontal.communities, "seed {seed}");
        assert_eq!(r.isolated, d.horizontal.isolated);
        assert!((r.modularity - d.horizontal.modularity).abs() < 1e-12);
    }
    eprintln!(
        "Algorithm 1 on the plant's A_f: {:.3} ms per full run (mean of 200 seeds)",
        start.elapsed().as_secs_f64() * 1e3 / 200.0
    );
}

#[test]
fn eigen_time_constants_give_the_same_split() {
    // Spec section 5 (b): the eigen values differ (x9 198.8 s, x23 9671 s) but the gap and
    // hence the split and the classification stay those of the paper.
    let sys = plant_system(&plant_model::Plant::default(), None).unwrap();
    let g = &sys.graph;
    let v = vertical_split(g, &sys.tau_eigen, &VerticalParams::default()).unwrap();
    assert_eq!(ids(g, &v.slow_states), ["x17", "x19", "x20", "x21", "x23"]);
    assert_eq!(ids(g, &v.slow_inputs), ["u3", "u5", "u6"]);
    assert_eq!(ids(g, &v.fast_outputs), ["y1"]);
    let (lo, hi) = v.gap.unwrap();
    assert!(
        (lo - 198.8).abs() < 0.5 && (hi - 9671.0).abs() < 5.0,
        "gap {lo} .. {hi}"
    );
}

#[test]
fn horizontal_first_matches_the_papers_figure_6_discussion() {
    // Fig. 6, lower: five subsystems, one holding a single slow state, one without slow
    // states; vertical first gives four, with all slow states in one.
    let sys = plant_system(&plant_model::Plant::default(), None).unwrap();
    let d = check_paper_decomposition(sys.graph.clone(), &sys.tau_diagonal);
    let (a, b) = (&d.comparison.vertical_first, &d.comparison.horizontal_first);
    assert_eq!((a.subsystems, a.slow_subsystems), (4, 1));
    assert_eq!(b.subsystems, 5);
    assert_eq!(b.single_state_subsystems, 1);
    let communities_without_slow = d
        .horizontal_first
        .communities
        .iter()
        .filter(|c| c.iter().all(|&i| !d.vertical.is_slow(i)))
        .count();
    assert_eq!(communities_without_slow, 1);
}
