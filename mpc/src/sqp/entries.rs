//! The entries of the QP's sparse matrices, collected in a fixed order: the first pass
//! records the pattern, later passes only overwrite the values.

/// Collects matrix entries in a fixed order: the first pass records the pattern, later passes
/// only overwrite values in the same order.
#[derive(Debug, Default)]
pub(super) struct Entries {
    /// (row, column) of each entry, in the order recorded.
    pub(super) at: Vec<(usize, usize)>,
    /// The entries' values, in the same order.
    pub(super) val: Vec<f64>,
    /// The next entry's position.
    pub(super) cursor: usize,
    /// This pass records the pattern.
    pub(super) recording: bool,
}

impl Entries {
    /// The next entry: recorded at `(r, c)` on the recording pass, else its value overwritten.
    pub(super) fn put(&mut self, r: usize, c: usize, v: f64) {
        if self.recording {
            self.at.push((r, c));
            self.val.push(v);
        } else {
            self.val[self.cursor] = v;
        }
        self.cursor += 1;
    }
}
