//! PNG figures of the study, numbered as the paper numbers them (`figNN_*.png`):
//!
//! | figure | what | where |
//! |---|---|---|
//! | 10 | day-ahead forecast against the realized w (t_a, S_ra, P_d, Q_o) | every capacity folder |
//! | 11 | the wholesale price p_se | every capacity folder |
//! | 12 | day-ahead against real-time regulation factor xi | every capacity folder |
//! | 13, 16, 18, 19 | power delivered against the instruction, building temperature | Case 1, Case 2, Case 3 at 15 % and 30 % |
//! | 14, 17 | electric and cooling power of each unit per controller, and zoomed-in panels (`_zoom`) | Case 1, Case 2 |
//! | 15 | storage states against the day-ahead references | Case 1 |
//! | 20 | the indices against the capacity, mean and spread over the seeds | the Case 3 folder |
//!
//! Capacities the paper draws no figure for get the same figures under descriptive names
//! (`power_and_temperature.png`, `units.png`, `storage.png`); `power.png` (one panel per
//! controller) has no number. [`scenario_figs`] draws Figures 10
//! to 12, [`runs`] Figures 13 to 19, [`sweep`] Figure 20.
//!
//! Text is drawn with plotters' `ttf` feature, which finds a sans-serif system font through
//! fontconfig (on Debian: packages `fontconfig` and `fonts-dejavu-core`).

use std::path::Path;

use scenario::Scenario;

use crate::closed_loop::RunOutput;
use crate::results::{Kind, Summary};

pub mod chart;
pub mod runs;
pub mod scenario_figs;
pub mod sweep;

pub use chart::PlotResult;

/// The figures of one capacity's runs, written into `dir`: Figures 10 to 12 of the scenario,
/// and the closed-loop figures under the paper's numbers where the paper has them.
pub fn capacity_figures(
    dir: &Path,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
    summary: &Summary,
) -> PlotResult {
    if let Some((_, first)) = runs.first() {
        scenario_figs::figures(dir, first, scenario, summary.capacity)?;
    }
    runs::figures(dir, runs, scenario, summary)
}
