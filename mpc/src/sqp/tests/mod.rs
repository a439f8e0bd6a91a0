//! Tests of the SQP, one file per subject: [`linear`] (a problem whose QP is written by hand),
//! [`reactor`] (a nonlinear economic problem against CasADi + IPOPT), [`closed_loop`] (the
//! reactor in closed loop), [`convergence`] (the convergence tests, the step corrections and
//! the settings' checks), [`convexity`] (the curvature as it is against clipped). The reactor and its closed loop serve `condensed_tests` too.

mod closed_loop;
mod convergence;
mod convexity;
mod linear;
mod reactor;
mod regularization;

pub(super) use closed_loop::closed_loop_on;
pub(super) use reactor::{converged_settings, ReactorCase};
