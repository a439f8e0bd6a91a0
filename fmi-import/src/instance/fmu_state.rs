//! FMU states: `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` and their
//! serialization, through handles that name their instance and slot.

use super::{Instance, Phase, StateHandle};
use crate::error::{Error, Result};
use crate::ffi::FmuStatePtr;
use crate::status::Status;

impl Instance {
    fn require_state_capability(&self) -> Result<()> {
        if self
            .shared
            .model_description
            .co_simulation
            .can_get_and_set_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canGetAndSetFMUstate",
            })
        }
    }

    fn slot_of(&self, handle: &StateHandle) -> Result<usize> {
        let live = handle.instance_id == self.id
            && handle.slot < self.states.len()
            && !self.states[handle.slot].is_null();
        if live {
            Ok(handle.slot)
        } else {
            Err(Error::InvalidState)
        }
    }

    fn store_state(&mut self, ptr: FmuStatePtr) -> StateHandle {
        let slot = if let Some(slot) = self.free_slots.pop() {
            self.states[slot] = ptr;
            slot
        } else {
            self.states.push(ptr);
            self.states.len() - 1
        };
        StateHandle {
            instance_id: self.id,
            slot,
        }
    }

    /// `fmi2GetFMUstate` into a new state.
    ///
    /// # Errors
    /// [`Error::NotSupported`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn save_state(&mut self) -> Result<StateHandle> {
        self.require_state_capability()?;
        self.guard(false)?;
        let f = self.shared.api.get_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2GetFMUstate",
        })?;
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: valid component; `ptr` is NULL so the FMU allocates a new state.
        let raw = unsafe { f(self.component, &mut ptr) };
        self.check("fmi2GetFMUstate", raw)?;
        if ptr.is_null() {
            return Err(Error::Call {
                function: "fmi2GetFMUstate",
                status: Status::Error,
                last_successful_time: None,
                last_message: Some("returned OK but no state".into()),
            });
        }
        Ok(self.store_state(ptr))
    }

    /// `fmi2GetFMUstate` into an existing state, which the FMU overwrites in place (no new
    /// allocation: the way to save and restore many times without growing memory).
    ///
    /// # Errors
    /// [`Error::InvalidState`], and as [`Instance::save_state`].
    pub fn update_state(&mut self, handle: &StateHandle) -> Result<()> {
        self.require_state_capability()?;
        self.guard(false)?;
        let slot = self.slot_of(handle)?;
        let f = self.shared.api.get_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2GetFMUstate",
        })?;
        let mut ptr = self.states[slot];
        // SAFETY: valid component; `ptr` is a state this FMU returned, to be reused.
        let raw = unsafe { f(self.component, &mut ptr) };
        // Whatever the status, the FMU owns `ptr` now; keep what it gave back.
        if !ptr.is_null() {
            self.states[slot] = ptr;
        }
        self.check("fmi2GetFMUstate", raw).map(drop)
    }

    /// `fmi2SetFMUstate`: restores a saved state (also allowed after fmi2Error, to roll back).
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::NotSupported`], [`Error::MissingSymbol`],
    /// [`Error::Call`].
    pub fn restore_state(&mut self, handle: &StateHandle) -> Result<()> {
        self.require_state_capability()?;
        self.guard(true)?;
        let slot = self.slot_of(handle)?;
        let f = self.shared.api.set_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2SetFMUstate",
        })?;
        // SAFETY: valid component and a live state of this instance.
        let raw = unsafe { f(self.component, self.states[slot]) };
        let was_error = self.phase == Phase::Error;
        self.check("fmi2SetFMUstate", raw)?;
        if was_error {
            // A successful restore makes the instance usable again (FMI 2.0.5 §2.1.3).
            self.phase = Phase::StepComplete;
        }
        Ok(())
    }

    /// `fmi2FreeFMUstate`.
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn free_state(&mut self, handle: StateHandle) -> Result<()> {
        let slot = self.slot_of(&handle)?;
        self.guard(true)?;
        let f = self.shared.api.free_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2FreeFMUstate",
        })?;
        let mut ptr = self.states[slot];
        // SAFETY: valid component and a live state of this instance.
        let raw = unsafe { f(self.component, &mut ptr) };
        self.states[slot] = std::ptr::null_mut();
        self.free_slots.push(slot);
        self.check("fmi2FreeFMUstate", raw).map(drop)
    }

    fn require_serialize(&self) -> Result<()> {
        self.require_state_capability()?;
        if self
            .shared
            .model_description
            .co_simulation
            .can_serialize_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canSerializeFMUstate",
            })
        }
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::NotSupported`], [`Error::MissingSymbol`],
    /// [`Error::Call`].
    pub fn serialize_state(&mut self, handle: &StateHandle) -> Result<Vec<u8>> {
        self.require_serialize()?;
        self.guard(true)?;
        let slot = self.slot_of(handle)?;
        let size_fn = self
            .shared
            .api
            .serialized_fmu_state_size
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2SerializedFMUstateSize",
            })?;
        let ser_fn = self
            .shared
            .api
            .serialize_fmu_state
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2SerializeFMUstate",
            })?;
        let mut size = 0usize;
        // SAFETY: valid component, live state, out pointer.
        let raw = unsafe { size_fn(self.component, self.states[slot], &mut size) };
        self.check("fmi2SerializedFMUstateSize", raw)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds `size` bytes as the FMU asked.
        let raw = unsafe {
            ser_fn(
                self.component,
                self.states[slot],
                bytes.as_mut_ptr().cast(),
                size,
            )
        };
        self.check("fmi2SerializeFMUstate", raw)?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` into a new state of this instance.
    ///
    /// # Errors
    /// [`Error::NotSupported`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<StateHandle> {
        self.require_serialize()?;
        self.guard(true)?;
        let f = self
            .shared
            .api
            .deserialize_fmu_state
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2DeSerializeFMUstate",
            })?;
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes; `ptr` NULL asks for a new state.
        let raw = unsafe { f(self.component, bytes.as_ptr().cast(), bytes.len(), &mut ptr) };
        self.check("fmi2DeSerializeFMUstate", raw)?;
        if ptr.is_null() {
            return Err(Error::Call {
                function: "fmi2DeSerializeFMUstate",
                status: Status::Error,
                last_successful_time: None,
                last_message: Some("returned OK but no state".into()),
            });
        }
        Ok(self.store_state(ptr))
    }
}
