//! FMU state snapshots (`fmi2GetFMUstate` ...) and their byte format
//! (`fmi2SerializeFMUstate`).
//!
//! A snapshot is the whole [`Core`]: state-machine state, time, experiment setup, x, u, z, w,
//! parameters and the integrator's step-size memory and counters (restoring the solver state
//! makes a restored run repeat itself bit for bit; OpenModelica #12260 shows what happens
//! otherwise).
//!
//! The serialized form stores only what the live calls can set (time and experiment setup,
//! x, u, z, w, parameters) plus the step-size memory and counters; the integrator's
//! tolerances and step limits are re-derived on restore from the tolerance and the
//! parameters, exactly as `fmi2ExitInitializationMode` derives them, so edited bytes cannot
//! install a zero tolerance or a step size that never advances. Every restored state then
//! passes [`crate::state_check::check_core`].
//!
//! Byte format (version 2), little endian, fixed length for this build:
//! `b"IESFMUS\0"`, `u32` format version, `u32` NX, `u32` number of parameters, `u32` interface
//! (0 ME, 1 CS), `u32` state bit, then `f64`s: time, start time, stop flag, stop time, tolerance
//! flag, tolerance, last successful time, step hint; `u64` accepted, rejected, evaluations;
//! `f64` x\[NX\], u\[NU\]; `i32` z\[NZ\]; `f64` w\[NW\], parameters.

use plant_model::{Integrator, Plant, NU, NW, NX, NZ};

use crate::instance::{Core, DEFAULT_RTOL};
use crate::state_machine::ModelState;
use crate::types::InterfaceType;
use crate::variables::PARAMETERS;

const MAGIC: &[u8; 8] = b"IESFMUS\0";
const VERSION: u32 = 2;
/// Marks a live snapshot allocated by this FMU (best-effort check of foreign pointers).
const LIVE: u64 = 0x01E5_F55A_9500_0001;

/// An FMU state.
#[derive(Debug, Clone)]
pub struct Snapshot {
    live: u64,
    interface: InterfaceType,
    core: Core,
}

/// Why bytes could not be deserialized.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SnapshotError {
    /// Wrong length.
    #[error("serialized FMU state has {found} bytes, expected {expected}")]
    Size {
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// Not ours.
    #[error("serialized FMU state does not start with the magic bytes of this FMU")]
    Magic,
    /// Other layout.
    #[error("serialized FMU state has format version {found}/{nx} states/{np} parameters, this FMU writes {VERSION}/{NX}/{}", PARAMETERS.len())]
    Layout {
        /// Version found.
        found: u32,
        /// NX found.
        nx: u32,
        /// Parameter count found.
        np: u32,
    },
    /// Corrupt field.
    #[error("serialized FMU state has an invalid {0}")]
    Field(&'static str),
    /// A parameter outside its physical domain (the message names it and the domain).
    #[error("serialized FMU state: {0}")]
    Parameter(String),
}

impl Snapshot {
    /// A snapshot of `core`.
    #[must_use]
    pub const fn new(interface: InterfaceType, core: Core) -> Self {
        Self {
            live: LIVE,
            interface,
            core,
        }
    }

    /// Whether this looks like a live snapshot of this FMU.
    #[must_use]
    pub const fn is_live(&self) -> bool {
        self.live == LIVE
    }

    /// Marks the snapshot dead just before it is freed.
    pub fn kill(&mut self) {
        self.live = 0;
    }

    /// Interface of the instance it came from.
    #[must_use]
    pub const fn interface(&self) -> InterfaceType {
        self.interface
    }

    /// The saved state.
    #[must_use]
    pub const fn core(&self) -> &Core {
        &self.core
    }

    /// Overwrites this snapshot (`fmi2GetFMUstate` with a non-NULL `*FMUstate` reuses it).
    pub fn overwrite(&mut self, other: Self) {
        *self = other;
    }

    /// Length of [`Snapshot::serialize`]'s output.
    #[must_use]
    pub const fn serialized_size() -> usize {
        8 + 4 * 5 + 8 * 8 + 8 * 3 + 8 * NX + 8 * NU + 4 * NZ + 8 * NW + 8 * PARAMETERS.len()
    }

    /// The bytes of the format described in the module docs.
    #[must_use]
    pub fn serialize(&self) -> Vec<u8> {
        let c = &self.core;
        let mut b = Vec::with_capacity(Self::serialized_size());
        b.extend_from_slice(MAGIC);
        let u32s = [
            VERSION,
            NX as u32,
            PARAMETERS.len() as u32,
            match self.interface {
                InterfaceType::ModelExchange => 0,
                InterfaceType::CoSimulation => 1,
            },
            u32::from(c.state.bit()),
        ];
        for v in u32s {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let flag = |o: Option<f64>| (if o.is_some() { 1.0 } else { 0.0 }, o.unwrap_or(0.0));
        let (stop_flag, stop) = flag(c.stop_time);
        let (tol_flag, tol) = flag(c.tolerance);
        let f64s = [
            c.time,
            c.start_time,
            stop_flag,
            stop,
            tol_flag,
            tol,
            c.last_successful_time,
            c.integrator.step_hint,
        ];
        for v in f64s {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let s = c.integrator.stats;
        for v in [s.accepted, s.rejected, s.evaluations] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in c.x.iter().chain(&c.u) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in c.z {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in c.w {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for p in PARAMETERS {
            b.extend_from_slice(&(p.get)(&c.plant.params).to_le_bytes());
        }
        b
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        // Lengths were checked up front, so `split_at` cannot run short; stay total anyway.
        let mut out = [0u8; N];
        let n = N.min(self.bytes.len());
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        out
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn f64s<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.f64())
    }
}

/// The integrator an instance would have in `core`'s state: the one of `fmi2Instantiate`
/// (`template`'s) before the end of initialization, else the one `fmi2ExitInitializationMode`
/// builds for the tolerance and parameters, taken from `template` or `current` when they have
/// the same (building it solves for the nominal point).
fn integrator_for(
    core: &Core,
    template: &Core,
    current: &Core,
) -> Result<Integrator, SnapshotError> {
    let before_init = |c: &Core| {
        matches!(
            c.state,
            ModelState::Instantiated | ModelState::InitializationMode
        )
    };
    if before_init(core) {
        return Ok(template.integrator.clone());
    }
    let rtol = core.tolerance.unwrap_or(DEFAULT_RTOL);
    let built_for_core = |c: &Core| {
        c.plant == core.plant
            && c.integrator.rtol == rtol
            && (!before_init(c) || c.plant == template.plant)
    };
    if let Some(c) = [current, template].into_iter().find(|c| built_for_core(c)) {
        return Ok(c.integrator.clone());
    }
    Integrator::for_plant(&core.plant, rtol)
        .map_err(|_| SnapshotError::Field("tolerance or parameters (no integrator for them)"))
}

/// Parses bytes written by [`Snapshot::serialize`]; `template` (the instance right after
/// `fmi2Instantiate`) supplies what the format does not store (the parameters that are not FMU
/// parameters), `template` or `current` (the instance now) the integrator when it was built
/// for the same tolerance and parameters.
pub fn deserialize(
    bytes: &[u8],
    template: &Core,
    current: &Core,
) -> Result<Snapshot, SnapshotError> {
    let expected = Snapshot::serialized_size();
    if bytes.len() != expected {
        return Err(SnapshotError::Size {
            expected,
            found: bytes.len(),
        });
    }
    if &bytes[..8] != MAGIC {
        return Err(SnapshotError::Magic);
    }
    let mut r = Reader { bytes: &bytes[8..] };
    let (version, nx, np) = (r.u32(), r.u32(), r.u32());
    if version != VERSION || nx as usize != NX || np as usize != PARAMETERS.len() {
        return Err(SnapshotError::Layout {
            found: version,
            nx,
            np,
        });
    }
    let interface = match r.u32() {
        0 => InterfaceType::ModelExchange,
        1 => InterfaceType::CoSimulation,
        _ => return Err(SnapshotError::Field("interface type")),
    };
    let state = u16::try_from(r.u32())
        .ok()
        .and_then(ModelState::from_bit)
        .ok_or(SnapshotError::Field("state-machine state"))?;
    let mut core = template.clone();
    core.state = state;
    core.time = r.f64();
    core.start_time = r.f64();
    let stop_flag = r.f64();
    let stop = r.f64();
    core.stop_time = (stop_flag != 0.0).then_some(stop);
    let tol_flag = r.f64();
    let tol = r.f64();
    core.tolerance = (tol_flag != 0.0).then_some(tol);
    core.last_successful_time = r.f64();
    let step_hint = r.f64();
    let stats = plant_model::integrate::Stats {
        accepted: r.u64(),
        rejected: r.u64(),
        evaluations: r.u64(),
    };
    core.x = r.f64s();
    core.u = r.f64s();
    core.z = std::array::from_fn(|_| r.i32());
    core.w = r.f64s();
    let mut params = core.plant.params.clone();
    for p in PARAMETERS {
        let v = r.f64();
        p.check(v).map_err(SnapshotError::Parameter)?;
        (p.set)(&mut params, v);
    }
    core.plant = Plant::new(params);
    if let Some(tol) = core.tolerance {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(SnapshotError::Field("tolerance (not in (0, 1))"));
        }
    }
    core.integrator = integrator_for(&core, template, current)?;
    core.integrator.step_hint = step_hint;
    core.integrator.stats = stats;
    let finite = [
        core.time,
        core.start_time,
        stop,
        tol,
        core.last_successful_time,
    ]
    .into_iter()
    .chain(core.x)
    .chain(core.u)
    .chain(core.w)
    .chain([step_hint])
    .all(f64::is_finite);
    if !finite {
        return Err(SnapshotError::Field("real value (not finite)"));
    }
    if core.z.iter().any(|&z| z != 0 && z != 1) {
        return Err(SnapshotError::Field("integer input (not 0 or 1)"));
    }
    Ok(Snapshot::new(interface, core))
}
