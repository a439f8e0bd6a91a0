//! FMU states: `fmi2GetFMUstate` / `fmi2SetFMUstate`, the addresses this instance handed
//! out, and `fmi2DeSerializeFMUstate` (every restored state checked as a live one).

use super::PlantInstance;
use crate::snapshot::{self, Snapshot};
use crate::state_check;
use crate::types::Status;

impl PlantInstance {
    /// `fmi2GetFMUstate`: a snapshot of the current simulation state.
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        Snapshot::new(self.interface, self.core.clone())
    }

    /// Records an FMU state handed out at `address`.
    pub fn register_state(&mut self, address: usize) {
        self.owned_states.insert(address);
    }

    /// Whether `address` is a live FMU state of this instance.
    #[must_use]
    pub fn owns_state(&self, address: usize) -> bool {
        self.owned_states.contains(&address)
    }

    /// Forgets the FMU state at `address`; false if it was not ours.
    pub fn unregister_state(&mut self, address: usize) -> bool {
        self.owned_states.remove(&address)
    }

    /// Takes all remaining FMU state addresses (at `fmi2FreeInstance`).
    pub fn take_states(&mut self) -> Vec<usize> {
        std::mem::take(&mut self.owned_states).into_iter().collect()
    }

    /// `fmi2SetFMUstate`.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Status {
        if snapshot.interface() != self.interface {
            return self.error(&format!(
                "fmi2SetFMUstate: the FMU state belongs to a {:?} instance, this one is {:?}",
                snapshot.interface(),
                self.interface
            ));
        }
        if let Err(e) =
            state_check::check_core(snapshot.core(), self.interface, &self.table, &self.nominals)
        {
            return self.error(&format!("fmi2SetFMUstate: invalid FMU state: {e}"));
        }
        self.core = snapshot.core().clone();
        self.cache = None;
        Status::Ok
    }

    /// `fmi2DeSerializeFMUstate`: parses the bytes, re-derives the integrator and checks the
    /// result as `fmi2SetFMUstate` does.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        let snap = snapshot::deserialize(bytes, &self.initial, &self.core)
            .map_err(|e| self.error(&format!("{F}: {e}")))?;
        state_check::check_core(snap.core(), snap.interface(), &self.table, &self.nominals)
            .map_err(|e| self.error(&format!("{F}: invalid FMU state: {e}")))?;
        Ok(snap)
    }
}
