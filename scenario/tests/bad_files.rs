//! Bad scenario files give an error that names the file, the field and what was expected.

use std::path::PathBuf;

use scenario::{Scenario, ScenarioError};

fn bad(name: &str) -> (PathBuf, String, ScenarioError) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad")
        .join(format!("{name}.toml"));
    let err = Scenario::load(&path).expect_err(name);
    let text = err.to_string();
    assert!(text.starts_with(&path.display().to_string()), "{text}");
    (path, text, err)
}

fn field_of(err: &ScenarioError) -> (&str, &str, Option<&str>) {
    match err {
        ScenarioError::Field {
            field,
            expected,
            found,
            ..
        } => (field, expected, found.as_deref()),
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn a_curve_with_22_values() {
    let (_, text, err) = bad("short-curve");
    assert_eq!(
        field_of(&err),
        (
            "day_ahead.t_a",
            "an array of 24 hourly values",
            Some("22 values")
        )
    );
    assert!(
        text.contains(
            "field `day_ahead.t_a`: expected an array of 24 hourly values, found 22 values"
        ),
        "{text}"
    );
}

#[test]
fn a_string_among_numbers() {
    let (_, text, err) = bad("string-in-curve");
    let (field, expected, found) = field_of(&err);
    assert_eq!(field, "day_ahead.p_d[0]", "{text}");
    assert!(expected.contains("f64"), "{text}");
    assert!(found.unwrap().contains("string"), "{text}");
}

#[test]
fn a_missing_price() {
    let (_, text, err) = bad("missing-price");
    let (field, _, found) = field_of(&err);
    assert_eq!(field, "prices.p_f", "{text}");
    assert_eq!(found, Some("nothing"));
}

#[test]
fn a_value_out_of_range() {
    let (_, text, err) = bad("out-of-range");
    assert_eq!(
        field_of(&err),
        ("day_ahead.xi_shape[0]", "a number in [-1, 1]", Some("1.7")),
        "{text}"
    );
}

#[test]
fn an_unknown_field() {
    let (_, text, err) = bad("unknown-field");
    let (field, expected, found) = field_of(&err);
    assert_eq!(field, "storage.capacity_kwh", "{text}");
    assert!(found.unwrap().contains("capacity_kwh"), "{text}");
    assert!(expected.contains("c_soc_initial"), "{text}");
}

#[test]
fn a_syntax_error_names_the_line() {
    let (_, text, err) = bad("syntax");
    assert!(matches!(err, ScenarioError::Syntax { .. }), "{text}");
    assert!(text.contains("line 32"), "{text}");
}

#[test]
fn an_unknown_storage_rule() {
    let (_, text, err) = bad("bad-rule");
    let (field, expected, _) = field_of(&err);
    assert_eq!(field, "storage.rule", "{text}");
    assert!(
        expected.contains("return-to-initial") && expected.contains("at-least-initial"),
        "{text}"
    );
}

#[test]
fn an_inverted_comfort_band() {
    let (_, text, err) = bad("inverted-band");
    assert_eq!(
        field_of(&err),
        (
            "comfort.occupied",
            "[min, max] with min < max",
            Some("[25.0, 22.0]")
        ),
        "{text}"
    );
}

#[test]
fn a_missing_file() {
    let err = Scenario::load("/nonexistent/day.toml").unwrap_err();
    assert!(matches!(err, ScenarioError::Io { .. }));
    assert!(err
        .to_string()
        .starts_with("/nonexistent/day.toml: cannot read"));
}
