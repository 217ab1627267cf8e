//! The files a scenario names (a region table's `table = "FILE"`): read from the disk,
//! relative to the scenario's directory, or taken from the set a batch carries (a shard's
//! `runs.jsonl` header), and every one read kept, by the name the scenario gives it, in
//! [`super::Problem::files`]. So a batch's fingerprint covers their contents, and `merge` and
//! `--resume` never read them from a path again.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where the named files are read.
#[derive(Debug, Clone, Copy)]
pub(super) enum Source<'a> {
    /// From the disk, names relative to this directory.
    Disk(&'a Path),
    /// From a set carried with the scenario, by name.
    Given(&'a BTreeMap<String, String>),
}

/// The files of one scenario being read.
#[derive(Debug)]
pub(super) struct Files<'a> {
    source: Source<'a>,
    read: RefCell<BTreeMap<String, String>>,
}

impl<'a> Files<'a> {
    pub(super) fn new(source: Source<'a>) -> Self {
        Files { source, read: RefCell::new(BTreeMap::new()) }
    }

    /// How messages name the file `name`: its path in backquotes, or its name and where it
    /// came from.
    pub(super) fn describe(&self, name: &str) -> String {
        match self.source {
            Source::Disk(dir) => format!("`{}`", dir.join(name).display()),
            Source::Given(_) => format!("`{name}` (carried in the batch's runs.jsonl)"),
        }
    }

    /// The text of `name`, at most `limit` bytes; the error says why not (without the name).
    pub(super) fn read(&self, name: &str, limit: u64) -> Result<String, String> {
        let too_big = |n: u64| format!("{n} bytes, more than the limit of {limit}");
        let text = match self.source {
            Source::Disk(dir) => {
                let path: PathBuf = dir.join(name);
                let meta = std::fs::metadata(&path).map_err(|err| format!("cannot be read: {err}"))?;
                if meta.len() > limit {
                    return Err(too_big(meta.len()));
                }
                std::fs::read_to_string(&path).map_err(|err| format!("cannot be read: {err}"))?
            }
            Source::Given(set) => {
                let t = set.get(name).ok_or_else(|| "is not among the files the batch carries".to_string())?;
                if t.len() as u64 > limit {
                    return Err(too_big(t.len() as u64));
                }
                t.clone()
            }
        };
        self.read.borrow_mut().insert(name.to_string(), text.clone());
        Ok(text)
    }

    /// Every file read, by name.
    pub(super) fn into_read(self) -> BTreeMap<String, String> {
        self.read.into_inner()
    }
}
