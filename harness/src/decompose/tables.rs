//! The text report of `ies decompose`: time constants, the split, Algorithm 1's communities,
//! the subsystems of both orders and their comparison (paper Fig. 6).

use std::io::Write;

use decomposition::{Decomposition, Subsystem};

fn join(d: &Decomposition, nodes: &[usize]) -> String {
    d.ids(nodes).join(", ")
}

fn print_subsystems(
    out: &mut impl Write,
    d: &Decomposition,
    subs: &[Subsystem],
) -> std::io::Result<()> {
    for s in subs {
        writeln!(out, "  {} ({:?})", s.name, s.scale)?;
        writeln!(out, "    states   {}", join(d, &s.states))?;
        writeln!(out, "    inputs   {}", join(d, &s.inputs))?;
        if !s.disturbances.is_empty() {
            writeln!(out, "    disturb. {}", join(d, &s.disturbances))?;
        }
        writeln!(out, "    outputs  {}", join(d, &s.outputs))?;
        writeln!(out, "    x-bar    {}", join(d, &s.coupled_states))?;
        writeln!(out, "    u-bar    {}", join(d, &s.coupled_inputs))?;
        if !s.coupled_disturbances.is_empty() {
            writeln!(out, "    w-bar    {}", join(d, &s.coupled_disturbances))?;
        }
    }
    Ok(())
}

pub fn print_tables(
    out: &mut impl Write,
    d: &Decomposition,
    build_seconds: f64,
) -> std::io::Result<()> {
    let g = &d.graph;
    let v = &d.vertical;
    writeln!(
        out,
        "graph A_e: {} nodes, {} edges (built in {:.1} ms); A_f: {} edges",
        g.node_count(),
        g.edge_count(),
        build_seconds * 1e3,
        d.fast_graph.edge_count()
    )?;
    writeln!(out, "\ntime constants (s):")?;
    for t in &v.time_constants {
        let tau = t
            .tau
            .map_or("inf (not decaying)".to_string(), |x| format!("{x:.4}"));
        writeln!(
            out,
            "  {:<5} {:<8} {:>20}  {:?}",
            t.id,
            g.nodes()[t.node].name,
            tau,
            t.scale
        )?;
    }
    if let Some((lo, hi)) = v.gap {
        writeln!(
            out,
            "largest gap: {lo:.4} s .. {hi:.4} s (ratio {:.1})",
            hi / lo
        )?;
    }
    if let (Some((f, tf)), Some((s, ts)), Some(eps)) = (v.tau_fast, v.tau_slow, v.epsilon) {
        writeln!(
            out,
            "epsilon = tau_f / tau_s = {tf:.4} ({}) / {ts:.4} ({}) = {eps:.5}",
            g.nodes()[f].id,
            g.nodes()[s].id
        )?;
    }
    writeln!(out, "x_s = {{{}}}", join(d, &v.slow_states))?;
    writeln!(out, "x_f = {{{}}}", join(d, &v.fast_states))?;
    writeln!(
        out,
        "u_s = {{{}}}, u_f = {{{}}}",
        join(d, &v.slow_inputs),
        join(d, &v.fast_inputs)
    )?;
    writeln!(
        out,
        "y_s = {{{}}}, y_f = {{{}}}",
        join(d, &v.slow_outputs),
        join(d, &v.fast_outputs)
    )?;
    let h = &d.horizontal;
    writeln!(
        out,
        "\nAlgorithm 1 on A_f: M = {:.4} with {} communities ({} loops, {} recurrences, {:.3} ms); Step 2.2 alone: M = {:.4}, {} communities",
        h.modularity,
        h.communities.len(),
        h.loops,
        h.recurrences,
        d.horizontal_seconds * 1e3,
        h.unconstrained_modularity,
        h.unconstrained_communities
    )?;
    for (k, c) in h.communities.iter().enumerate() {
        writeln!(out, "  community {}: {}", k + 1, join(d, c))?;
    }
    writeln!(out, "  isolated: {}", join(d, &h.isolated))?;
    writeln!(
        out,
        "\nsubsystems, vertical first (eq. 3 and eq. 9; fast outputs shared, Remark 1):"
    )?;
    print_subsystems(out, d, &d.subsystems)?;
    let hf = &d.horizontal_first;
    writeln!(
        out,
        "\nhorizontal first: Algorithm 1 on A_e: M = {:.4} with {} communities",
        hf.modularity,
        hf.communities.len()
    )?;
    for (k, c) in hf.communities.iter().enumerate() {
        writeln!(out, "  community {}: {}", k + 1, join(d, c))?;
    }
    writeln!(
        out,
        "subsystems, horizontal first (each community split by time scale):"
    )?;
    print_subsystems(out, d, &d.horizontal_first_subsystems)?;
    let (a, b) = (&d.comparison.vertical_first, &d.comparison.horizontal_first);
    writeln!(
        out,
        "\ncomparison (paper Fig. 6)        vertical first   horizontal first"
    )?;
    writeln!(
        out,
        "  subsystems                     {:>14}   {:>16}",
        a.subsystems, b.subsystems
    )?;
    writeln!(
        out,
        "  states per subsystem           {:>14}   {:>16}",
        format!("{:?}", a.states_per_subsystem),
        format!("{:?}", b.states_per_subsystem)
    )?;
    writeln!(
        out,
        "  subsystems with slow states    {:>14}   {:>16}",
        a.slow_subsystems, b.slow_subsystems
    )?;
    writeln!(
        out,
        "  single-state subsystems        {:>14}   {:>16}",
        a.single_state_subsystems, b.single_state_subsystems
    )?;
    writeln!(
        out,
        "  communities mixing time scales {:>14}   {:>16}",
        a.mixed_time_scale_communities, b.mixed_time_scale_communities
    )?;
    writeln!(
        out,
        "  coupling edges                 {:>14}   {:>16}",
        a.coupling_edges, b.coupling_edges
    )?;
    writeln!(
        out,
        "  coupling links (pairs)         {:>14}   {:>16}",
        a.coupling_links, b.coupling_links
    )?;
    Ok(())
}
