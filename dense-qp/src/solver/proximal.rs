//! Proximal-point iterations for a Hessian that is only positive semidefinite
//! ([`Solver::set_matrices_proximal`](super::Solver::set_matrices_proximal)): each a dual
//! active-set solve of the QP with `1/2 sum_j prox_j (x_j - c_j)^2` added, the centre `c` moved
//! to each solution, ended by the QP itself on a settled working set ([`crate::finish`]).

use super::{sorted_set, Start, Work};
use crate::factor::Factorization;
use crate::finish;
use crate::settings::Settings;
use crate::solution::{ActiveConstraint, Constraint, Solution, Status};
use crate::vectors::Vectors;

impl Work {
    /// The proximal iterations on `fz` (whose proximal weights are set) from the working set
    /// `start`, within [`Settings::max_iter`] dual active-set iterations and
    /// [`Settings::max_proximal`] proximal ones.
    pub(super) fn proximal(
        &mut self,
        fz: &Factorization,
        settings: &Settings,
        v: &Vectors<'_>,
        start: &[ActiveConstraint],
    ) -> Solution {
        let n = fz.n;
        let prox = fz.prox.as_deref().unwrap_or(&[]);
        let tol = settings.proximal_tol * (1.0 + v.f.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        let mut centre = vec![0.0; n];
        let mut shifted = v.f.to_vec();
        let mut iterations = 0;
        let mut outer = 0;
        // The working set of the proximal iteration before, sorted, and whether the QP was
        // already tried on a settled working set (once per solve).
        let mut before: Option<Vec<(Constraint, bool)>> = None;
        let mut tried = false;
        loop {
            for ((s, f), (p, c)) in shifted.iter_mut().zip(v.f).zip(prox.iter().zip(&centre)) {
                *s = f - p * c;
            }
            let budget = settings.max_iter - iterations.min(settings.max_iter);
            let from = if outer == 0 {
                Start::Set(start)
            } else {
                Start::Resume
            };
            let mut s = self.solve_once(fz, settings, v, &shifted, from, budget.max(1));
            iterations += s.iterations;
            outer += 1;
            let change =
                s.x.iter()
                    .zip(&centre)
                    .zip(prox)
                    .fold(0.0f64, |a, ((x, c), p)| a.max(p * (x - c).abs()));
            s.iterations = iterations;
            if s.status == Status::PrimalInfeasible
                || (s.status == Status::Optimal && change <= tol)
            {
                return s;
            }
            let set = sorted_set(&s.active_set);
            let settled = !tried && before.as_ref() == Some(&set);
            let limit = s.status == Status::IterationLimit
                || outer >= settings.max_proximal
                || iterations >= settings.max_iter;
            if settled || limit {
                tried = true;
                if let Some(done) =
                    finish::on_working_set(fz, v, &s.active_set, settings.finish_tol, iterations)
                {
                    return done;
                }
            }
            if limit {
                s.status = Status::IterationLimit;
                return s;
            }
            before = Some(set);
            centre.copy_from_slice(&s.x);
        }
    }
}
