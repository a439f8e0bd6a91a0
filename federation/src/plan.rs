//! The day-ahead plan as bytes ([`crate::wire`], every f64 bit for bit), so that it is computed
//! once and handed to every federate (`ies federate --plan FILE`; `--local` writes the file)
//! instead of each process solving the same MILP again.

use plant_model::{NU, NZ};
use schedule::{Schedule, SolveStats};

use crate::wire::{Reader, WireError, Writer};

const MAGIC: &[u8; 8] = b"IESPLAN1";
/// Values per vector at most (a day has 24 hours, 25 boundaries).
const MAX_HOURS: usize = 64;

fn put_values(w: &mut Writer, v: &[f64]) {
    w.len(v.len());
    w.f64s(v);
}

fn get_values(r: &mut Reader<'_>, what: &'static str) -> Result<Vec<f64>, WireError> {
    let n = r.len(what, MAX_HOURS)?;
    (0..n).map(|_| r.f64(what)).collect()
}

fn put_count(w: &mut Writer, v: usize) {
    w.u32(u32::try_from(v).unwrap_or(u32::MAX));
}

/// The bytes of `plan`.
pub fn encode(plan: &Schedule) -> Vec<u8> {
    let mut w = Writer::default();
    w.bytes(MAGIC);
    w.f64(plan.capacity);
    put_values(&mut w, &plan.baseline_kw);
    w.len(plan.z.len());
    for z in &plan.z {
        for &v in z {
            w.i32(v);
        }
    }
    put_values(&mut w, &plan.soc_ref);
    put_values(&mut w, &plan.sot_ref);
    w.f64(plan.soc_initial);
    w.f64(plan.sot_initial);
    put_values(&mut w, &plan.xi_day_ahead);
    w.len(plan.u.len());
    for u in &plan.u {
        w.f64s(u);
    }
    for v in [
        &plan.t_br_plan,
        &plan.predicted_p_sl_kw,
        &plan.steady_p_sl_kw,
        &plan.headroom_up_kw,
        &plan.headroom_down_kw,
    ] {
        put_values(&mut w, v);
    }
    w.f64(plan.profit_cad);
    let s = &plan.stats;
    w.f64(s.sample_ms);
    w.f64(s.solve_ms);
    put_count(&mut w, s.columns);
    put_count(&mut w, s.binaries);
    put_count(&mut w, s.rows);
    w.str(&s.status);
    w.f64(s.mip_gap);
    w.f64(s.objective);
    w.into_bytes()
}

/// Parses `bytes`.
pub fn decode(bytes: &[u8]) -> Result<Schedule, WireError> {
    let mut r = Reader::new(bytes);
    if r.take("magic", MAGIC.len())? != MAGIC {
        return Err(WireError::Invalid {
            what: "magic",
            why: "not a day-ahead plan of ies federate".into(),
        });
    }
    let capacity = r.f64("capacity")?;
    let baseline_kw = get_values(&mut r, "baseline")?;
    let n = r.len("z", MAX_HOURS)?;
    let mut z = Vec::with_capacity(n);
    for _ in 0..n {
        let mut h = [0; NZ];
        for v in &mut h {
            *v = r.i32("z")?;
        }
        z.push(h);
    }
    let soc_ref = get_values(&mut r, "soc_ref")?;
    let sot_ref = get_values(&mut r, "sot_ref")?;
    let soc_initial = r.f64("soc_initial")?;
    let sot_initial = r.f64("sot_initial")?;
    let xi_day_ahead = get_values(&mut r, "xi_day_ahead")?;
    let n = r.len("u", MAX_HOURS)?;
    let u = (0..n)
        .map(|_| r.f64_array::<NU>("u"))
        .collect::<Result<Vec<_>, _>>()?;
    let t_br_plan = get_values(&mut r, "t_br_plan")?;
    let predicted_p_sl_kw = get_values(&mut r, "predicted_p_sl")?;
    let steady_p_sl_kw = get_values(&mut r, "steady_p_sl")?;
    let headroom_up_kw = get_values(&mut r, "headroom_up")?;
    let headroom_down_kw = get_values(&mut r, "headroom_down")?;
    let profit_cad = r.f64("profit")?;
    let stats = SolveStats {
        sample_ms: r.f64("sample_ms")?,
        solve_ms: r.f64("solve_ms")?,
        columns: r.u32("columns")? as usize,
        binaries: r.u32("binaries")? as usize,
        rows: r.u32("rows")? as usize,
        status: r.str("status", 256)?,
        mip_gap: r.f64("mip_gap")?,
        objective: r.f64("objective")?,
    };
    r.finish()?;
    let hours = baseline_kw.len();
    let hourly = [
        z.len(),
        soc_ref.len(),
        sot_ref.len(),
        xi_day_ahead.len(),
        u.len(),
        predicted_p_sl_kw.len(),
        steady_p_sl_kw.len(),
        headroom_up_kw.len(),
        headroom_down_kw.len(),
    ];
    if hours != scenario::HOURS
        || hourly.iter().any(|&n| n != hours)
        || t_br_plan.len() != hours + 1
    {
        return Err(WireError::Invalid {
            what: "plan",
            why: format!(
                "hourly vectors of {hourly:?} and {} boundaries for {hours} hours",
                t_br_plan.len()
            ),
        });
    }
    Ok(Schedule {
        capacity,
        baseline_kw,
        z,
        soc_ref,
        sot_ref,
        soc_initial,
        sot_initial,
        xi_day_ahead,
        u,
        t_br_plan,
        predicted_p_sl_kw,
        steady_p_sl_kw,
        headroom_up_kw,
        headroom_down_kw,
        profit_cad,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Schedule {
        let h = scenario::HOURS;
        let v = |a: f64| (0..h).map(|i| a + i as f64 / 7.0).collect::<Vec<_>>();
        Schedule {
            capacity: 0.25,
            baseline_kw: v(500.0),
            z: (0..h).map(|i| [1, 0, (i % 2) as i32, 1]).collect(),
            soc_ref: v(0.3),
            sot_ref: v(0.4),
            soc_initial: 0.5,
            sot_initial: 0.1 + f64::EPSILON,
            xi_day_ahead: v(-0.1),
            u: (0..h).map(|i| [i as f64 / 3.0; NU]).collect(),
            t_br_plan: (0..=h).map(|i| 24.0 - i as f64 / 11.0).collect(),
            predicted_p_sl_kw: v(1.0),
            steady_p_sl_kw: v(2.0),
            headroom_up_kw: v(3.0),
            headroom_down_kw: v(4.0),
            profit_cad: -12.345,
            stats: SolveStats {
                sample_ms: 1.5,
                solve_ms: 900.25,
                columns: 1234,
                binaries: 96,
                rows: 2000,
                status: "Optimal".into(),
                mip_gap: 1e-5,
                objective: 42.0,
            },
        }
    }

    #[test]
    fn a_plan_travels_bit_for_bit_and_a_bad_one_is_refused() {
        let p = plan();
        let bytes = encode(&p);
        let q = decode(&bytes).unwrap();
        assert_eq!(encode(&q), bytes);
        assert_eq!(q.t_br_plan, p.t_br_plan);
        assert_eq!(q.stats.status, "Optimal");
        assert!(decode(&bytes[..bytes.len() - 1]).is_err());
        assert!(decode(b"IESPLAN2rest").is_err());
        let mut short = p.clone();
        short.soc_ref.pop();
        assert!(decode(&encode(&short)).is_err());
    }
}
