//! The TCP ports of one federation on this machine, reserved so that federations running side by
//! side (the tests, benchmarks, several users) never share one.
//!
//! HELICS's zmq broker listens on its port P and P + 1, and hands every federate that joins a
//! port of its own for the core's receive socket: by default P + 5, P + 6, ... in join order,
//! without asking the operating system whether the port is free. Two causes of "Unable to
//! connect to broker" follow, both seen on this machine: a port handed out is taken by another
//! federation's broker or federate, or by the source port of any outgoing TCP connection (the
//! kernel draws those from the ephemeral range, `/proc/sys/net/ipv4/ip_local_port_range`, which
//! is where a broker on a port the OS chose lives, with the ports after it). A [`PortBlock`]
//! is a run of consecutive ports outside the ephemeral range, every one of them free when
//! reserved and locked for the federation's lifetime against every other `ies` process (a lock
//! file per slot of [`SLOT`] ports in the temporary directory; the lock goes with the process,
//! however it ends): the broker on its first two ports and, with HELICS's `--portstart`, the
//! federates on the rest.

use std::fs::File;
use std::net::TcpListener;
use std::path::PathBuf;

/// Ports per lock slot; a block spans whole slots.
pub const SLOT: u16 = 32;

/// The lowest port a block takes (below: ports of well-known services).
pub const LOWEST: u16 = 10240;

/// Ports HELICS itself uses when nothing else is given (the zmq broker's 23404 to 23406 and the
/// ports it hands out after them): a broker started by hand with its defaults keeps them.
const HELICS_DEFAULTS: std::ops::Range<u16> = 23400..23800;

/// Errors of reserving ports.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// A block of this many ports does not fit where blocks go.
    #[error("a block of {len} ports does not fit in {lowest}..=65535 outside the ephemeral range {ephemeral:?}")]
    TooLong {
        /// Ports asked for.
        len: usize,
        /// The lowest port of a block.
        lowest: u16,
        /// The kernel's ephemeral range.
        ephemeral: (u16, u16),
    },
    /// A given range leaves the valid ports.
    #[error("ports {start}..{end} leave the range 1024..=65535")]
    OutOfRange {
        /// First port.
        start: u32,
        /// One past the last port.
        end: u32,
    },
    /// A given range overlaps the kernel's ephemeral range, where outgoing connections take
    /// their source ports.
    #[error("ports {start}..{end} overlap the ephemeral range {ephemeral:?} (net.ipv4.ip_local_port_range), whose ports any outgoing connection may hold")]
    Ephemeral {
        /// First port.
        start: u16,
        /// One past the last port.
        end: u32,
        /// The kernel's ephemeral range.
        ephemeral: (u16, u16),
    },
    /// A given port is in use (or reserved by another federation of this machine).
    #[error("port {port} is in use: {why}")]
    Busy {
        /// The port.
        port: u16,
        /// Why it cannot be taken.
        why: String,
    },
    /// Every block was in use.
    #[error("no free block of {len} ports on 127.0.0.1 outside the ephemeral range")]
    NoneFree {
        /// Ports asked for.
        len: usize,
    },
    /// The lock files.
    #[error("the port lock {path}: {source}")]
    Lock {
        /// The lock file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// Ports a broker needs, then one per federate and as many again for federates that ask twice
/// (a core retries its port request when the broker is slow to answer).
pub fn ports_for(federates: usize) -> usize {
    2 + 2 * federates.max(1)
}

/// Consecutive ports reserved for one federation, held until dropped.
#[derive(Debug)]
pub struct PortBlock {
    start: u16,
    len: u16,
    _locks: Vec<File>,
}

impl PortBlock {
    /// A free block of `len` ports outside the ephemeral range, chosen and locked here.
    pub fn reserve(len: usize) -> Result<Self, PortError> {
        let ephemeral = ephemeral_range();
        let too_long = || PortError::TooLong {
            len,
            lowest: LOWEST,
            ephemeral,
        };
        let len16 = u16::try_from(len).map_err(|_| too_long())?;
        let slots = len16.div_ceil(SLOT).max(1);
        if slots > u16::MAX / SLOT {
            return Err(too_long());
        }
        let candidates: Vec<u16> = (LOWEST / SLOT..=u16::MAX / SLOT - slots + 1)
            .map(|s| s * SLOT)
            .filter(|&start| {
                let end = u32::from(start) + u32::from(slots * SLOT);
                let clear_of =
                    |r: std::ops::Range<u32>| end <= r.start || u32::from(start) >= r.end;
                clear_of(u32::from(ephemeral.0)..u32::from(ephemeral.1) + 1)
                    && clear_of(u32::from(HELICS_DEFAULTS.start)..u32::from(HELICS_DEFAULTS.end))
            })
            .collect();
        if candidates.is_empty() {
            return Err(too_long());
        }
        // Every process starts its search elsewhere, so that side-by-side reservations rarely
        // contend for the same lock.
        let first = scatter() % candidates.len();
        for i in 0..candidates.len() {
            let start = candidates[(first + i) % candidates.len()];
            match Self::try_take(start, len16) {
                Ok(block) => return Ok(block),
                Err(PortError::Lock { path, source }) => {
                    return Err(PortError::Lock { path, source })
                }
                Err(_) => continue,
            }
        }
        Err(PortError::NoneFree { len })
    }

    /// The block `start..start + len` (`ies federate --port-start`): refused when it leaves the
    /// ports 1024 to 65535, overlaps the ephemeral range, or when a port of it is in use or
    /// reserved by another federation.
    pub fn at(start: u16, len: usize) -> Result<Self, PortError> {
        let end = u32::from(start) + len as u32;
        if start < 1024 || end > u32::from(u16::MAX) + 1 || len == 0 {
            return Err(PortError::OutOfRange {
                start: u32::from(start),
                end,
            });
        }
        let ephemeral = ephemeral_range();
        if u32::from(start) <= u32::from(ephemeral.1) && end > u32::from(ephemeral.0) {
            return Err(PortError::Ephemeral {
                start,
                end,
                ephemeral,
            });
        }
        Self::try_take(start, len as u16)
    }

    /// Locks the slots of `start..start + len`, then checks that every port is free.
    fn try_take(start: u16, len: u16) -> Result<Self, PortError> {
        let dir = std::env::temp_dir().join("ies-federation-ports");
        std::fs::create_dir_all(&dir).map_err(|source| PortError::Lock {
            path: dir.clone(),
            source,
        })?;
        let last = u32::from(start) + u32::from(len) - 1;
        let mut locks = Vec::new();
        for slot in u32::from(start) / u32::from(SLOT)..=last / u32::from(SLOT) {
            let path = dir.join(format!("slot-{slot}.lock"));
            let file = File::options()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|source| PortError::Lock {
                    path: path.clone(),
                    source,
                })?;
            match try_lock(&file) {
                Ok(true) => locks.push(file),
                Ok(false) => {
                    return Err(PortError::Busy {
                        port: (slot * u32::from(SLOT)).max(u32::from(start)) as u16,
                        why: "reserved by another federation of this machine".into(),
                    })
                }
                Err(source) => return Err(PortError::Lock { path, source }),
            }
        }
        for port in start..=last as u16 {
            if let Err(e) = TcpListener::bind(("127.0.0.1", port)) {
                return Err(PortError::Busy {
                    port,
                    why: e.to_string(),
                });
            }
        }
        Ok(Self {
            start,
            len,
            _locks: locks,
        })
    }

    /// The broker's port (it listens on this one and the next).
    pub fn broker_port(&self) -> u16 {
        self.start
    }

    /// The first port the broker hands to its federates (HELICS's `--portstart`).
    pub fn federate_start(&self) -> u16 {
        self.start + 2
    }

    /// How many federates the block has ports for ([`ports_for`]).
    pub fn federates(&self) -> usize {
        usize::from(self.len.saturating_sub(2)) / 2
    }

    /// The block's ports, `first..=last`.
    pub fn range(&self) -> std::ops::RangeInclusive<u16> {
        self.start..=self.start + (self.len - 1)
    }

    /// The zmq broker's options for `federates` federates on 127.0.0.1 inside the block.
    pub fn broker_options(&self, federates: usize) -> String {
        format!(
            "--federates={federates} --localinterface=127.0.0.1 --port={} --portstart={} --loglevel=error",
            self.broker_port(),
            self.federate_start()
        )
    }
}

/// Takes `file`'s exclusive lock without waiting: false when another open file holds it (the
/// lock goes with the file, or with the process however it ends).
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a descriptor this `File` keeps open; no memory is passed.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// The kernel's ephemeral port range (Linux's default when it cannot be read).
pub fn ephemeral_range() -> (u16, u16) {
    std::fs::read_to_string("/proc/sys/net/ipv4/ip_local_port_range")
        .ok()
        .and_then(|s| {
            let mut it = s.split_whitespace().map(|v| v.parse::<u16>().ok());
            Some((it.next()??, it.next()??))
        })
        .unwrap_or((32768, 60999))
}

/// A number that differs between processes and calls.
fn scatter() -> usize {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.finish() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_are_free_outside_the_ephemeral_range_and_never_shared() {
        let (lo, hi) = ephemeral_range();
        let blocks: Vec<PortBlock> = (0..6)
            .map(|i| PortBlock::reserve(ports_for(1 + 20 * i)).unwrap())
            .collect();
        for (i, b) in blocks.iter().enumerate() {
            let r = b.range();
            assert!(*r.end() < lo || *r.start() > hi, "{r:?} in {lo}..={hi}");
            assert!(*r.start() >= LOWEST);
            assert!(b.federates() > 20 * i);
            for other in &blocks[..i] {
                let o = other.range();
                assert!(
                    r.end() < o.start() || r.start() > o.end(),
                    "{r:?} and {o:?}"
                );
            }
        }
        // Taken while held, by this process or any other.
        let start = *blocks[0].range().start();
        let e = PortBlock::at(start, 4).unwrap_err();
        assert!(matches!(e, PortError::Busy { .. }), "{e}");
        drop(blocks);
        PortBlock::at(start, 4).unwrap();
    }

    #[test]
    fn a_given_block_is_refused_out_of_range_or_in_use() {
        for (start, len) in [(80, 4), (65530, 10), (LOWEST, 0)] {
            let e = PortBlock::at(start, len).unwrap_err();
            assert!(matches!(e, PortError::OutOfRange { .. }), "{start}: {e}");
        }
        let (lo, _) = ephemeral_range();
        let e = PortBlock::at(lo - 2, 4).unwrap_err();
        assert!(e.to_string().contains("ephemeral range"), "{e}");
        let taken = PortBlock::reserve(4).unwrap();
        let port = taken.broker_port() + 3;
        drop(taken);
        let _listener = TcpListener::bind(("127.0.0.1", port)).unwrap();
        let e = PortBlock::at(port - 3, 4).unwrap_err();
        assert!(
            e.to_string().contains(&format!("port {port} is in use")),
            "{e}"
        );
    }
}
