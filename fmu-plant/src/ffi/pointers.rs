//! Raw pointers to safe references, each check naming the argument in the error it logs.

use std::ffi::c_void;

use crate::instance::PlantInstance;
use crate::snapshot::Snapshot;
use crate::state_machine::Function;
use crate::types::{Fmi2FmuState, Status};

/// A slice from a C array, or an error naming the argument when it is NULL with `n > 0`.
///
/// # Safety
/// `p` is NULL or points to `n` initialized elements valid for the returned lifetime.
pub(super) unsafe fn slice<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'a [T], Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(inst.report(
            Status::Error,
            &format!("{}: {what} is NULL but its length is {n}", f.name()),
        ));
    }
    // SAFETY: non-null and, by the caller contract, valid for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Mutable twin of [`slice`].
///
/// # Safety
/// `p` is NULL or points to `n` writable elements valid for the returned lifetime.
pub(super) unsafe fn slice_mut<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'a mut [T], Status> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(inst.report(
            Status::Error,
            &format!("{}: {what} is NULL but its length is {n}", f.name()),
        ));
    }
    // SAFETY: non-null and, by the caller contract, valid and writable for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A writable out-parameter, or an error naming it when NULL.
///
/// # Safety
/// `p` is NULL or valid for writes.
pub(super) unsafe fn out<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *mut T,
) -> Result<&'a mut T, Status> {
    // SAFETY: NULL is handled by `as_mut`; otherwise valid by the caller contract.
    unsafe { p.as_mut() }
        .ok_or_else(|| inst.report(Status::Error, &format!("{}: {what} is NULL", f.name())))
}

/// An FMU state created by this instance, or an error.
///
/// # Safety
/// Every address registered in `inst` is a live `Box<Snapshot>` (the boundary registers only
/// its own allocations and unregisters before freeing), so only registered pointers are
/// dereferenced.
pub(super) unsafe fn snapshot_ref<'a>(
    inst: &PlantInstance,
    f: Function,
    s: Fmi2FmuState,
) -> Result<&'a mut Snapshot, Status> {
    if s.is_null() {
        return Err(inst.report(Status::Error, &format!("{}: FMUstate is NULL", f.name())));
    }
    if !inst.owns_state(s as usize) {
        return Err(inst.report(
            Status::Error,
            &format!(
                "{}: FMUstate {s:p} was not created by this instance or was already freed",
                f.name()
            ),
        ));
    }
    // SAFETY: registered, hence a live `Box<Snapshot>` allocated by this instance.
    let snap = unsafe { &mut *s.cast::<Snapshot>() };
    if snap.is_live() {
        Ok(snap)
    } else {
        Err(inst.report(
            Status::Error,
            &format!("{}: FMUstate is corrupted", f.name()),
        ))
    }
}

/// Stores `snap` in `*slot`: a new registered allocation when the slot is NULL, otherwise
/// the existing state of this instance is overwritten (FMI 2.0.5: reuse `*FMUstate`).
///
/// # Safety
/// As [`snapshot_ref`].
pub(super) unsafe fn store_snapshot(
    inst: &mut PlantInstance,
    f: Function,
    slot: &mut Fmi2FmuState,
    snap: Snapshot,
) -> Result<Status, Status> {
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        inst.register_state(p as usize);
        *slot = p.cast::<c_void>();
    } else {
        // SAFETY: forwarded contract.
        unsafe { snapshot_ref(inst, f, *slot) }?.overwrite(snap);
    }
    Ok(Status::Ok)
}
