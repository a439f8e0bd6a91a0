//! FMU states: get, set, free, serialize, deserialize (the snapshots of [`crate::snapshot`],
//! owned by the instance that made them).

use super::pointers::{out, slice, slice_mut, snapshot_ref, store_snapshot};
use crate::snapshot::Snapshot;
use crate::types::{Fmi2Byte, Fmi2FmuState, Status};

fmi2_function! {
    /// `fmi2GetFMUstate`: reuses `*FMUstate` when it is not NULL.
    fn fmi2GetFMUstate(c, state: *mut Fmi2FmuState) as GetFmuState,
    |inst| {
        let slot = out(inst, F, "FMUstate", state)?;
        let snap = inst.snapshot();
        store_snapshot(inst, F, slot, snap)
    }
}

fmi2_function! {
    /// `fmi2SetFMUstate`: the state passes the checks of `state_check` first.
    fn fmi2SetFMUstate(c, state: Fmi2FmuState) as SetFmuState,
    |inst| {
        let snap = snapshot_ref(inst, F, state)?.clone();
        Ok(inst.restore(&snap))
    }
}

fmi2_function! {
    /// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to NULL (NULL: nothing to do).
    fn fmi2FreeFMUstate(c, state: *mut Fmi2FmuState) as FreeFmuState,
    |inst| {
        let slot = out(inst, F, "FMUstate", state)?;
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        snapshot_ref(inst, F, *slot)?.kill();
        inst.unregister_state(*slot as usize);
        // SAFETY: allocated by `Box::into_raw` in `fmi2GetFMUstate` or
        // `fmi2DeSerializeFMUstate`, freed once here; the slot is cleared.
        drop(Box::from_raw(slot.cast::<Snapshot>()));
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2SerializedFMUstateSize`.
    fn fmi2SerializedFMUstateSize(c, state: Fmi2FmuState, size: *mut usize) as SerializedFmuStateSize,
    |inst| {
        snapshot_ref(inst, F, state)?;
        *out(inst, F, "size", size)? = Snapshot::serialized_size();
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2SerializeFMUstate`.
    fn fmi2SerializeFMUstate(c, state: Fmi2FmuState, bytes: *mut Fmi2Byte, size: usize) as SerializeFmuState,
    |inst| {
        let data = snapshot_ref(inst, F, state)?.serialize();
        if size < data.len() {
            return Err(inst.report(
                Status::Error,
                &format!(
                    "fmi2SerializeFMUstate: size = {size} is smaller than fmi2SerializedFMUstateSize = {}",
                    data.len()
                ),
            ));
        }
        let buf = slice_mut(inst, F, "serializedState", bytes.cast::<u8>(), data.len())?;
        buf.copy_from_slice(&data);
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2DeSerializeFMUstate`: reuses `*FMUstate` when it is not NULL; the state passes the
    /// checks of `state_check` first.
    fn fmi2DeSerializeFMUstate(c, bytes: *const Fmi2Byte, size: usize, state: *mut Fmi2FmuState) as DeSerializeFmuState,
    |inst| {
        let data = slice(inst, F, "serializedState", bytes.cast::<u8>(), size)?;
        let slot = out(inst, F, "FMUstate", state)?;
        let snap = inst.deserialize(data)?;
        store_snapshot(inst, F, slot, snap)
    }
}
