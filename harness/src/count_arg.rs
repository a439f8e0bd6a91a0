//! Whole-number options of the command line. clap reads `-1` given to an unsigned option as an
//! unknown argument ("unexpected argument '-1' found"); these parsers take the sign and refuse
//! a value below the option's least one with the range (`-1 is not in 1..=...`).

use clap::builder::RangedI64ValueParser;

/// A whole number (a count, a seed) of at least `min`.
#[must_use]
pub fn at_least<T>(min: i64) -> RangedI64ValueParser<T>
where
    T: TryFrom<i64> + Clone + Send + Sync + 'static,
    <T as TryFrom<i64>>::Error: std::error::Error + Send + Sync + 'static,
{
    RangedI64ValueParser::new().range(min..)
}
