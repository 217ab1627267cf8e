//! The crate is `#![no_std]` and uses neither `std` nor `alloc` outside its unit tests.
//! (The library build itself enforces this: under `#![no_std]` the `std` paths do not
//! resolve. This test guards the attribute and the absence of opt-outs.)

use std::fs;
use std::path::Path;

#[test]
fn lib_is_no_std_and_uses_no_std_or_alloc() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = fs::read_to_string(src.join("lib.rs")).unwrap();
    let first_code = lib.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with("//")).unwrap();
    assert_eq!(first_code, "#![no_std]");

    for entry in fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        let text = fs::read_to_string(&path).unwrap();
        // Only code before the unit-test module counts.
        let code = text.split("#[cfg(test)]").next().unwrap();
        for bad in ["extern crate std", "extern crate alloc", "std::", "alloc::"] {
            assert!(!code.contains(bad), "{} uses `{bad}`", path.display());
        }
    }
}
