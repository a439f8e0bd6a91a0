//! The federates of one site: the plant and, for P1, the slow EMPC and the fast agents `fast1`,
//! `fast2`, ...; for the supervisory baselines P2 to P4, the upper layer and the lower trackers
//! `lower1`, `lower2`, ...

use std::fmt;
use std::str::FromStr;

/// A federate's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The plant: ies.fmu through fmi-import, the closed-loop master.
    Plant,
    /// The slow EMPC (60 s).
    Slow,
    /// Fast agent j (0-based; `fast1` is 0).
    Fast(usize),
    /// The aggregator of a fleet of sites (one per federation, [`crate::grid`]).
    Aggregator,
    /// The supervisory upper layer (60 s).
    Upper,
    /// Lower tracker i of the supervisory baselines (0-based; `lower1` is 0).
    Lower(usize),
}

impl Role {
    /// The roles of a site with `fast` fast agents, the plant first.
    pub fn all(fast: usize) -> Vec<Role> {
        let mut v = vec![Role::Plant, Role::Slow];
        v.extend((0..fast).map(Role::Fast));
        v
    }

    /// The roles of a site of a supervisory baseline with `lowers` lower trackers, the plant
    /// first.
    pub fn supervisory(lowers: usize) -> Vec<Role> {
        let mut v = vec![Role::Plant, Role::Upper];
        v.extend((0..lowers).map(Role::Lower));
        v
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Role::Plant => f.write_str("plant"),
            Role::Slow => f.write_str("slow"),
            Role::Fast(j) => write!(f, "fast{}", j + 1),
            Role::Aggregator => f.write_str("aggregator"),
            Role::Upper => f.write_str("upper"),
            Role::Lower(i) => write!(f, "lower{}", i + 1),
        }
    }
}

/// An unknown role name.
#[derive(Debug, thiserror::Error)]
#[error(
    "unknown role {0:?} (expected plant, slow, fast1, fast2, ..., upper, lower1, lower2, ..., aggregator)"
)]
pub struct UnknownRole(pub String);

impl FromStr for Role {
    type Err = UnknownRole;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "plant" => Ok(Role::Plant),
            "slow" => Ok(Role::Slow),
            "aggregator" => Ok(Role::Aggregator),
            "upper" => Ok(Role::Upper),
            other => {
                let numbered = |prefix: &str| {
                    other
                        .strip_prefix(prefix)
                        .and_then(|n| n.parse::<usize>().ok())
                        .filter(|&n| n >= 1)
                        .map(|n| n - 1)
                };
                numbered("fast")
                    .map(Role::Fast)
                    .or_else(|| numbered("lower").map(Role::Lower))
                    .ok_or_else(|| UnknownRole(s.to_string()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_round_trip() {
        for r in Role::all(3).into_iter().chain(Role::supervisory(6)) {
            assert_eq!(r.to_string().parse::<Role>().unwrap(), r);
        }
        assert_eq!("lower3".parse::<Role>().unwrap(), Role::Lower(2));
        assert!("lower0".parse::<Role>().is_err());
        assert_eq!("fast2".parse::<Role>().unwrap(), Role::Fast(1));
        assert_eq!("aggregator".parse::<Role>().unwrap(), Role::Aggregator);
        assert!("fast0".parse::<Role>().is_err());
        assert!("grid".parse::<Role>().is_err());
    }
}
