//! The last steady states of (11c) the slow model found, by their exact inputs.
//!
//! A stage's steady state is needed several times at one point: its dynamics and its objective
//! each solve (11c) at the same `(x_s, u, z, w)` from the same guess (the linearization's two
//! dual passes, the line search's two evaluations in numbers). The Newton iteration is
//! deterministic, so the answer kept from the first solve is the one the second would find, to
//! the bit.

use std::sync::{Arc, Mutex};

use nalgebra::{Dyn, LU};
use plant_model::{NU, NW, NX, NZ};

/// Entries kept (the stages linearized at once on rayon's threads put theirs in one list).
const ENTRIES: usize = 8;

/// The inputs of one steady-state solve, compared bit for bit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Key(Vec<u64>);

impl Key {
    /// The key of a solve from the slow states `xs`, inputs `u`, modes `z`, disturbances `w`
    /// and the Newton iteration's starting point `guess`.
    pub fn new(xs: &[f64], u: &[f64; NU], z: &[i32; NZ], w: &[f64; NW], guess: &[f64; NX]) -> Self {
        let bits = xs
            .iter()
            .chain(u)
            .chain(w)
            .chain(guess)
            .map(|v| v.to_bits())
            .chain(z.iter().map(|&m| u64::from(m as u32)));
        Self(bits.collect())
    }
}

/// A solved steady state: the full state and the LU factors of `J_ff` there.
pub(super) type Steady = ([f64; NX], LU<f64, Dyn, Dyn>);

/// The most recent solves, newest first, shared by the clones of a model (the objective's copy
/// and the dynamics' solve the same stages; a clone has the same plant, so the same answers).
#[derive(Default, Clone)]
pub(super) struct SteadyCache(Arc<Mutex<Vec<Entry>>>);

/// One kept solve: its inputs and its answer (`None`: no steady state was found).
type Entry = (Key, Option<Steady>);

impl SteadyCache {
    /// The kept answer for `key` (`Some(None)`: the solve failed), if any.
    pub fn get(&self, key: &Key) -> Option<Option<Steady>> {
        let kept = self.0.lock().ok()?;
        kept.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
    }

    /// Keeps `value` as the answer for `key`.
    pub fn put(&self, key: Key, value: Option<Steady>) {
        if let Ok(mut kept) = self.0.lock() {
            kept.insert(0, (key, value));
            kept.truncate(ENTRIES);
        }
    }
}

impl std::fmt::Debug for SteadyCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.0.lock().map(|k| k.len()).unwrap_or(0);
        write!(f, "SteadyCache({n} kept)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn keeps_the_newest_answers_by_their_exact_inputs() {
        let cache = SteadyCache::default();
        let (u, z, w, guess) = ([0.5; NU], [1; NZ], [2.0; NW], [3.0; NX]);
        let lu = DMatrix::<f64>::identity(2, 2).lu();
        let key = |x: f64| Key::new(&[x, 1.0], &u, &z, &w, &guess);
        cache.put(key(0.0), Some(([7.0; NX], lu.clone())));
        assert_eq!(cache.get(&key(0.0)).unwrap().unwrap().0, [7.0; NX]);
        // -0.0 is another input (bit for bit), and a failed solve is kept as one.
        assert!(cache.get(&key(-0.0)).is_none());
        cache.put(key(1.0), None);
        assert!(matches!(cache.get(&key(1.0)), Some(None)));
        for i in 0..ENTRIES {
            cache.put(key(10.0 + i as f64), None);
        }
        assert!(matches!(cache.get(&key(10.0)), Some(None)));
        assert!(cache.get(&key(0.0)).is_none(), "the oldest entries go");
        let copy = cache.clone();
        copy.put(key(20.0), None);
        assert!(
            matches!(cache.get(&key(20.0)), Some(None)),
            "clones share their answers"
        );
    }
}
