//! The checks every controller's settings pass before a controller is built from them
//! (`DempcSettings::validate`, `SupervisorySettings::validate`): a value outside its range is a
//! typed [`SettingsError`] naming the setting, never a problem that fails later inside a
//! solve.

/// A setting outside the range where the controller is defined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting {setting} = {value} must be {rule}")]
pub struct SettingsError {
    /// The setting, as its field is named (`fast_horizons[1]`, `upper.dt`).
    pub setting: String,
    /// The offending value as written.
    pub value: String,
    /// What the value must be.
    pub rule: &'static str,
}

impl SettingsError {
    fn new(setting: &str, value: impl ToString, rule: &'static str) -> Self {
        Self {
            setting: setting.to_owned(),
            value: value.to_string(),
            rule,
        }
    }

    /// The same error with its setting named inside `group` (`upper` + `dt` = `upper.dt`).
    pub fn within(mut self, group: &str) -> Self {
        self.setting = format!("{group}.{}", self.setting);
        self
    }
}

/// `value` finite and above zero (sample times).
pub fn positive(setting: &str, value: f64) -> Result<(), SettingsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::new(setting, value, "finite and above 0"))
    }
}

/// `value` finite and not below zero (weights, thresholds).
pub fn non_negative(setting: &str, value: f64) -> Result<(), SettingsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SettingsError::new(setting, value, "finite and at least 0"))
    }
}

/// `value` in `(0, 1]` (a fraction of an input's range).
pub fn fraction(setting: &str, value: f64) -> Result<(), SettingsError> {
    if value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(SettingsError::new(setting, value, "in (0, 1]"))
    }
}

/// `value` at least 1 (horizons, iteration counts, substep factors).
pub fn at_least_one(setting: &str, value: usize) -> Result<(), SettingsError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(SettingsError::new(setting, value, "at least 1"))
    }
}

/// An MPC's SQP settings through [`mpc::SqpSettings::validate`], its field named as the
/// engine names it (`tol_step`, `hessian.regularization`).
pub fn sqp_settings(settings: &mpc::SqpSettings) -> Result<(), SettingsError> {
    settings.validate().map_err(|e| SettingsError {
        setting: e.setting.to_owned(),
        value: e.value,
        rule: e.rule,
    })
}

/// Every element of `values` through `check`, each named as its index (`slow_alpha[2]`).
pub fn each<T: Copy>(
    setting: &str,
    values: &[T],
    check: fn(&str, T) -> Result<(), SettingsError>,
) -> Result<(), SettingsError> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| check(&format!("{setting}[{i}]"), v))
}

/// Runs checks of this module on fields of a settings value, each field named once and
/// reported as it is spelled (`fast_r_1.0`): `check_fields!(s; positive: [dt],
/// non_negative: [psi, r.0])` calls `positive("dt", s.dt)?` and so on, in the order written,
/// and is `Ok(())` when all pass.
macro_rules! check_fields {
    ($s:expr; $($rule:ident: [$($field:ident $(. $sub:tt)*),* $(,)?]),* $(,)?) => {{
        let s = &$s;
        $($(
            $crate::shared::settings_check::$rule(
                concat!(stringify!($field) $(, ".", stringify!($sub))*),
                s.$field $(.$sub)*,
            )?;
        )*)*
        Ok::<(), $crate::shared::SettingsError>(())
    }};
}
pub(crate) use check_fields;

/// `slow_dt` a whole multiple of `fast_dt` (both already positive): the slow layer acts at
/// fast sampling instants.
pub fn multiple_of(setting: &str, slow_dt: f64, fast_dt: f64) -> Result<(), SettingsError> {
    let ratio = slow_dt / fast_dt;
    if ratio >= 1.0 && (ratio - ratio.round()).abs() <= 1e-9 * ratio {
        Ok(())
    } else {
        Err(SettingsError::new(
            setting,
            slow_dt,
            "a whole multiple of the fast sample time",
        ))
    }
}

/// The setting that `validate` refuses first after `change` is applied to the default
/// settings (for the controllers' tests of their `validate`).
#[cfg(test)]
pub(crate) fn first_refused<S: Default>(
    validate: fn(&S) -> Result<(), SettingsError>,
    change: impl FnOnce(&mut S),
) -> String {
    let mut settings = S::default();
    change(&mut settings);
    validate(&settings)
        .expect_err("the changed settings are refused")
        .setting
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_passes_its_range_and_names_what_fails() {
        assert!(positive("dt", 5.0).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(positive("dt", bad).unwrap_err().setting, "dt");
        }
        assert!(non_negative("psi", 0.0).is_ok());
        assert!(non_negative("psi", -1e-9).is_err());
        assert!(non_negative("psi", f64::NAN).is_err());
        assert!(fraction("f", 1.0).is_ok());
        for bad in [0.0, 1.5, f64::NAN] {
            assert!(fraction("f", bad).is_err(), "{bad}");
        }
        assert!(at_least_one("c_max", 1).is_ok());
        assert!(at_least_one("c_max", 0).is_err());
        assert!(multiple_of("slow_dt", 60.0, 5.0).is_ok());
        assert!(multiple_of("slow_dt", 62.5, 5.0).is_err());
        assert!(multiple_of("slow_dt", 2.0, 5.0).is_err());
        assert_eq!(
            each("h", &[1, 0, 2], at_least_one).unwrap_err().setting,
            "h[1]"
        );
        struct S {
            dt: f64,
            r: (f64, f64),
        }
        let s = S {
            dt: 1.0,
            r: (0.5, -1.0),
        };
        let checked = || check_fields!(s; positive: [dt], non_negative: [r.0, r.1]);
        assert_eq!(checked().unwrap_err().setting, "r.1");
        let e = fraction("dt", 2.0).unwrap_err().within("upper");
        assert_eq!(e.to_string(), "setting upper.dt = 2 must be in (0, 1]");
    }
}
