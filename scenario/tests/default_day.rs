//! The default scenario and its realizations.

use scenario::{Case, Interp, Scenario, HOURS, MINUTES};

fn day() -> Scenario {
    Scenario::default_day().unwrap()
}

#[test]
fn the_file_on_disk_is_the_compiled_in_default() {
    let from_disk = Scenario::load(scenario::DEFAULT_SCENARIO_PATH).unwrap();
    let mut compiled = day();
    compiled.source = from_disk.source.clone();
    assert_eq!(from_disk, compiled);
}

#[test]
fn design_hour_reproduces_the_plant_nominal_disturbances() {
    let d = day();
    assert_eq!(d.design_hour, 12);
    let w = d.day_ahead.hour(d.design_hour);
    assert_eq!(w, [30.0, 995.2, 57.5, 65.0]);
    // At 12:30 the linear reading passes through the samples too.
    assert_eq!(d.day_ahead.disturbance(12.5 * 3600.0), w);
}

#[test]
fn day_ahead_curves_have_the_documented_shape() {
    let d = day();
    let (ta_lo, ta_hi) = d.day_ahead.t_a.range();
    assert!((22.4..22.6).contains(&ta_lo) && (31.9..32.0).contains(&ta_hi));
    // Irradiance is zero at night and peaks at the design hour.
    let s = d.day_ahead.s_ra.values();
    assert!(s[..5].iter().chain(&s[20..]).all(|&v| v == 0.0));
    assert_eq!(d.day_ahead.s_ra.range().1, 995.2);
    let kwh_per_m2 = s.iter().sum::<f64>() / 1000.0;
    assert!((8.5..9.3).contains(&kwh_per_m2), "{kwh_per_m2}");
    // Prices: cheapest at 04 h, dearest at 17 h; p_cm = p_pn = 1.5 p_se.
    let p = d.prices.p_se.values();
    let argmin = (0..HOURS).min_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    let argmax = (0..HOURS).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    assert_eq!((argmin, argmax), (4, 17));
    assert_eq!(d.prices.p_cm(17.2 * 3600.0), 1.5 * 45.5);
    assert_eq!(d.prices.p_pn(4.0 * 3600.0), 1.5 * 8.2);
    assert_eq!((d.prices.p_mg, d.prices.p_f), (80.0, 0.2));
    // Comfort band: occupied 08-19 h.
    assert_eq!(d.comfort.band(7.99 * 3600.0), [20.0, 27.0]);
    assert_eq!(d.comfort.band(8.0 * 3600.0), [22.0, 25.0]);
    assert_eq!(d.comfort.band(18.99 * 3600.0), [22.0, 25.0]);
    assert_eq!(d.comfort.band(19.0 * 3600.0), [20.0, 27.0]);
    assert_eq!(d.comfort.distance(10.0 * 3600.0, 25.5), 0.5);
    assert_eq!(d.comfort.distance(10.0 * 3600.0, 21.0), 1.0);
    assert_eq!(d.comfort.distance(10.0 * 3600.0, 23.0), 0.0);
}

#[test]
fn real_time_curves_stay_within_six_percent_of_the_day_ahead() {
    let d = day();
    let r = d.realize(0.25).unwrap();
    let mut max_dev: f64 = 0.0;
    let mut sum_sq = 0.0;
    let mut n = 0.0;
    for m in 0..MINUTES {
        let t = 60.0 * m as f64 + 30.0;
        let base = d.day_ahead.disturbance_with(t, Interp::Linear);
        let rt = r.disturbance(t);
        for j in 0..4 {
            if base[j] == 0.0 {
                assert_eq!(rt[j], 0.0, "night irradiance stays zero");
                continue;
            }
            let dev = rt[j] / base[j] - 1.0;
            max_dev = max_dev.max(dev.abs());
            sum_sq += dev * dev;
            n += 1.0;
        }
    }
    let sigma = (sum_sq / n).sqrt();
    assert!(max_dev <= 0.06 + 1e-12, "{max_dev}");
    assert!(max_dev > 0.04, "the bound is approached: {max_dev}");
    assert!((0.014..0.026).contains(&sigma), "{sigma}");
}

#[test]
fn real_time_xi_is_bounded_gaussian_around_the_day_ahead_and_held_per_minute() {
    let d = day();
    for c in [0.05, 0.25, 0.30] {
        let r = d.realize(c).unwrap();
        let xi = r.xi.values();
        assert!(xi.iter().all(|x| x.abs() <= c + 1e-15));
        // Held over the minute.
        assert_eq!(r.xi(60.0 * 313.0), r.xi(60.0 * 313.0 + 59.9));
        // Centred on the day-ahead factor (the mean of the residual is small against c).
        let resid: Vec<f64> = (0..MINUTES)
            .map(|m| xi[m] - r.xi_day_ahead(60.0 * m as f64))
            .collect();
        let mean = resid.iter().sum::<f64>() / MINUTES as f64;
        assert!(mean.abs() < 0.05 * c, "c = {c}: mean residual {mean}");
        // It really moves: requests change from minute to minute.
        let changes = xi.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(changes > 1000, "{changes}");
    }
}

#[test]
fn case_presets_follow_the_paper() {
    let d = day();
    assert_eq!(Case::One.capacities(), vec![0.25]);
    assert_eq!(Case::Two.capacities(), vec![0.0]);
    assert_eq!(
        Case::Three.capacities(),
        vec![0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3]
    );
    let two = Case::Two.realize(&d).unwrap();
    assert!(two[0].xi.values().iter().all(|&x| x == 0.0));
    let three = Case::Three.realize(&d).unwrap();
    assert_eq!(three.len(), 7);
    // Same seed, same weather for every capacity; only xi differs.
    for r in &three {
        assert_eq!(r.seed, d.generator.seed);
        assert_eq!(r.t_a, three[0].t_a);
        assert_eq!(r.q_o, three[0].q_o);
    }
    assert_eq!(three[5].xi, Case::One.realize(&d).unwrap()[0].xi);
    assert!(Case::from_number(4).is_err());
    assert!(d.realize(1.5).is_err());
}

#[test]
fn same_seed_same_curves_other_seed_other_curves() {
    let d = day();
    let a = scenario::realize(&d, 0.25, 7).unwrap();
    let b = scenario::realize(&d, 0.25, 7).unwrap();
    let c = scenario::realize(&d, 0.25, 8).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.p_d, c.p_d);
    assert_ne!(a.xi, c.xi);
}

#[test]
fn csv_export_records_the_seed_and_every_minute() {
    let r = day().realize(0.25).unwrap();
    let text = r.to_csv().unwrap();
    assert!(text.starts_with("# seed = 20210715\n# capacity = 0.25\n"));
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), MINUTES + 1);
    assert_eq!(rows[0], "minute,t_s,t_a,s_ra,p_d,q_o,xi");
    let row313: Vec<f64> = rows[314].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(row313[1], 18_780.0);
    assert_eq!(row313[6], r.xi(18_780.0));
    assert_eq!(row313[4], r.disturbance(18_780.0)[2]);
}

#[test]
fn pinned_values_of_the_default_seed() {
    // These pin the generator across machines and versions: ChaCha8 + ziggurat normals are
    // defined bit for bit. If this test fails after a dependency update, the curves changed.
    let r = day().realize(0.25).unwrap();
    let got = [
        r.t_a.values()[0],
        r.s_ra.values()[750],
        r.p_d.values()[313],
        r.q_o.values()[1439],
        r.xi.values()[313],
        r.xi.values()[314],
    ];
    let want = PINNED;
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= 1e-12 * w.abs().max(1.0), "{got:?}");
    }
}

const PINNED: [f64; 6] = [
    25.916144679663038,
    1006.42540935127,
    22.568563220325903,
    21.572290888334425,
    -0.024629453929850526,
    -0.12487338465245361,
];
