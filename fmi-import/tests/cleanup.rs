//! An interrupted program leaves no extraction folder: `remove_extraction_folders` removes the
//! folder of every open FMU (what a SIGINT/SIGTERM handler calls before exiting), and the FMUs
//! dropped afterwards do not mind. In its own test binary: the registry is process-wide.

mod common;

use common::lag_fmu;
use fmi_import::{extraction_folders, remove_extraction_folders, Fmu};

#[test]
fn every_open_extraction_folder_is_listed_and_removed_on_request() {
    let path = lag_fmu("cleanup");
    let a = Fmu::open(&path).unwrap();
    let b = Fmu::open(&path).unwrap();
    let mut inst = a.instantiate("still-running", false).unwrap();
    let dirs = [
        a.unpacked_dir().to_path_buf(),
        b.unpacked_dir().to_path_buf(),
    ];
    for d in &dirs {
        assert!(d.is_dir(), "{}", d.display());
        assert!(extraction_folders().contains(d));
    }

    let mut removed = remove_extraction_folders();
    removed.sort();
    let mut expected = dirs.to_vec();
    expected.sort();
    assert_eq!(removed, expected);
    for d in &dirs {
        assert!(!d.exists(), "{} is still there", d.display());
    }
    assert!(extraction_folders().is_empty());

    // The loaded binary stays mapped: the instance still works, and dropping is quiet.
    inst.setup_experiment(None, 0.0, None).unwrap();
    drop(inst);
    drop(a);
    drop(b);

    // A folder closed normally leaves the registry too.
    let c = Fmu::open(&path).unwrap();
    let dir = c.unpacked_dir().to_path_buf();
    drop(c);
    assert!(!dir.exists());
    assert!(extraction_folders().is_empty());
    assert!(remove_extraction_folders().is_empty());
}
