//! The federates of one site: the plant, the slow EMPC and the fast agents `fast1`, `fast2`, ...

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
}

impl Role {
    /// The roles of a site with `fast` fast agents, the plant first.
    pub fn all(fast: usize) -> Vec<Role> {
        let mut v = vec![Role::Plant, Role::Slow];
        v.extend((0..fast).map(Role::Fast));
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
        }
    }
}

/// An unknown role name.
#[derive(Debug, thiserror::Error)]
#[error("unknown role {0:?} (expected plant, slow, fast1, fast2, ..., aggregator)")]
pub struct UnknownRole(pub String);

impl FromStr for Role {
    type Err = UnknownRole;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "plant" => Ok(Role::Plant),
            "slow" => Ok(Role::Slow),
            "aggregator" => Ok(Role::Aggregator),
            other => other
                .strip_prefix("fast")
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|&n| n >= 1)
                .map(|n| Role::Fast(n - 1))
                .ok_or_else(|| UnknownRole(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_round_trip() {
        for r in Role::all(3) {
            assert_eq!(r.to_string().parse::<Role>().unwrap(), r);
        }
        assert_eq!("fast2".parse::<Role>().unwrap(), Role::Fast(1));
        assert_eq!("aggregator".parse::<Role>().unwrap(), Role::Aggregator);
        assert!("fast0".parse::<Role>().is_err());
        assert!("grid".parse::<Role>().is_err());
    }
}
