//! A scenario the scenario crate accepts is never refused by the FMU: the day-ahead bounds are
//! the plant's physical ranges (`plant_model::variables::DISTURBANCES`, what the FMU checks)
//! over the generator's largest deviation, so every real-time value stays inside them.

use plant_model::variables::DISTURBANCES;
use scenario::bounds::day_ahead_range;
use scenario::{realize, Scenario, ScenarioError, DEFAULT_SCENARIO_TOML};

const FIELDS: [&str; 4] = ["t_a", "s_ra", "p_d", "q_o"];

/// The default scenario with `relative_bound` and `relative_sigma` set and the day-ahead curve
/// `field` at `value` every hour.
fn edited(field: &str, value: f64, bound: f64, sigma: f64) -> Result<Scenario, ScenarioError> {
    let mut t: toml::Table = DEFAULT_SCENARIO_TOML.parse().unwrap();
    t["day_ahead"][field] = toml::Value::Array(vec![toml::Value::Float(value); 24]);
    t["generator"]["relative_bound"] = toml::Value::Float(bound);
    t["generator"]["relative_sigma"] = toml::Value::Float(sigma);
    Scenario::parse(&toml::to_string(&t).unwrap(), "edited.toml")
}

#[test]
fn the_largest_legal_day_ahead_values_realize_inside_the_fmu_ranges() {
    let b = 0.5;
    for (j, field) in FIELDS.iter().enumerate() {
        let spec = &DISTURBANCES[j];
        let (lo, hi) = day_ahead_range(j, b);
        for v in [lo, hi] {
            let day = edited(field, v, b, 0.5).unwrap_or_else(|e| panic!("{field} {v}: {e}"));
            for seed in 0..10 {
                let r = realize(&day, 0.25, seed).unwrap();
                let curve = [&r.t_a, &r.s_ra, &r.p_d, &r.q_o][j];
                for &w in curve.values() {
                    assert!(spec.physically_possible(w, 0.0), "{field} {w}");
                }
                // The clamp is reached: the bound is the physical range itself, not a margin.
                let extreme = curve.values().iter().fold(0.0f64, |m, w| m.max(w.abs()));
                assert!(
                    extreme >= 0.999 * v.abs() * (1.0 + b) || v == 0.0,
                    "{field}"
                );
            }
        }
    }
}

#[test]
fn a_day_ahead_value_the_fmu_would_refuse_in_real_time_is_refused_with_the_reason() {
    // The old bounds allowed t_a = 55 degC with a 50 % deviation: 82.5 degC in real time, and
    // S_ra = 1400 W/m2: 2100 W/m2, both beyond what the FMU accepts (60 degC, 1500 W/m2).
    for (field, value) in [("t_a", 55.0), ("s_ra", 1400.0)] {
        let err = edited(field, value, 0.5, 0.02).expect_err(field);
        let text = err.to_string();
        assert!(
            text.contains(&format!("field `day_ahead.{field}[0]`")),
            "{text}"
        );
        assert!(text.contains("the FMU's physical range"), "{text}");
        assert!(text.contains("generator.relative_bound"), "{text}");
    }
    // The same values are legal with a deviation small enough.
    assert!(edited("t_a", 55.0, 0.06, 0.02).is_ok());
    assert!(edited("s_ra", 1400.0, 0.06, 0.02).is_ok());
}

#[test]
fn a_scenario_built_in_code_past_the_checks_is_refused_at_realization() {
    let mut day = Scenario::default_day().unwrap();
    day.generator.relative_bound = 0.5;
    day.generator.relative_sigma = 0.5;
    day.day_ahead.t_a = scenario::Curve::hourly([59.0; 24]);
    let err = realize(&day, 0.25, 1).expect_err("over 60 degC");
    assert!(err.to_string().contains("real-time t_a"), "{err}");
}
