//! Index arithmetic of the decision vector `w = [x_0, u_0, .., x_N, s_1, .., s_N]`.

/// Index arithmetic of the decision vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub nx: usize,
    pub nu: usize,
    pub ns: usize,
    pub horizon: usize,
    pub n: usize,
}

impl Layout {
    pub fn ix(&self, k: usize) -> usize {
        k * (self.nx + self.nu)
    }
    pub fn iu(&self, k: usize) -> usize {
        k * (self.nx + self.nu) + self.nx
    }
    /// Slacks of stage `k` in `1..=N`.
    pub fn is(&self, k: usize) -> usize {
        self.n_states_inputs() + (k - 1) * self.ns
    }
    pub fn n_states_inputs(&self) -> usize {
        self.horizon * (self.nx + self.nu) + self.nx
    }
}
