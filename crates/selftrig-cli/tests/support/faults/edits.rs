//! Edits from outside of the journal `--resume` goes on with (`runs.jsonl`, or the pending
//! `runs.jsonl.new`): the last line cut (as a kill leaves it), a bit flipped, a digit of a
//! number changed. Each says what it did, or `None` when the file has no record line to edit.

use super::rng::Rng;
use super::snapshot;
use std::path::Path;

/// The byte ranges of the lines of `bytes` (line feed included; a torn last line too).
fn lines(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'\n' {
            v.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < bytes.len() {
        v.push((start, bytes.len()));
    }
    v
}

/// Cuts `dir/runs.jsonl` inside its last line, when that is a record (line 2 or later): at
/// least its line feed goes, at least its first byte stays.
pub fn truncate_last(dir: &Path, salt: u64) -> Option<String> {
    let name = snapshot::live(dir);
    let path = dir.join(name);
    let bytes = std::fs::read(&path).ok()?;
    let ls = lines(&bytes);
    if ls.len() < 2 {
        return None;
    }
    let (start, end) = *ls.last().unwrap();
    let cut = start + 1 + (salt % (end - start - 1).max(1) as u64) as usize;
    std::fs::write(&path, &bytes[..cut.min(end - 1).max(start + 1)]).unwrap();
    Some(format!("cut {name}:{} to {} of its {} bytes", ls.len(), cut - start, end - start))
}

/// The complete record lines of `bytes`: their 1-based numbers and byte ranges (line feed
/// excluded).
fn records(bytes: &[u8]) -> Vec<(usize, usize, usize)> {
    lines(bytes).into_iter().enumerate().skip(1).filter(|(_, (_, e))| bytes[e - 1] == b'\n').map(|(i, (s, e))| (i + 1, s, e - 1)).collect()
}

/// Whether `new` reads as another JSON value than `old` (or not at all).
fn differs(old: &[u8], new: &[u8]) -> bool {
    match (serde_json::from_slice::<serde_json::Value>(old), serde_json::from_slice::<serde_json::Value>(new)) {
        (Ok(a), Ok(b)) => a != b,
        _ => true,
    }
}

/// An edited record line: the file's name, the line's number and what was done.
pub type Edited = (&'static str, usize, String);

/// Applies the first of up to 64 candidate edits of a record line (drawn from `salt` by
/// `choose`, which returns the byte index in the line and its new value) that changes what
/// the line says.
fn edit_record(dir: &Path, salt: u64, choose: impl Fn(&mut Rng, &[u8]) -> Option<(usize, u8)>) -> Option<Edited> {
    let name = snapshot::live(dir);
    let path = dir.join(name);
    let mut bytes = std::fs::read(&path).ok()?;
    let recs = records(&bytes);
    if recs.is_empty() {
        return None;
    }
    let mut rng = Rng::new(salt);
    for _ in 0..64 {
        let (n, s, e) = rng.pick(&recs);
        let line = bytes[s..e].to_vec();
        let Some((i, b)) = choose(&mut rng, &line) else { continue };
        let mut new = line.clone();
        new[i] = b;
        if b != b'\n' && new != line && differs(&line, &new) {
            bytes[s + i] = b;
            std::fs::write(&path, &bytes).unwrap();
            let what = format!("{name}:{n} byte {i}: {:?} -> {:?}", line[i] as char, b as char);
            return Some((name, n, what));
        }
    }
    None
}

/// Flips one bit of one record line.
pub fn flip_bit(dir: &Path, salt: u64) -> Option<Edited> {
    edit_record(dir, salt, |rng, line| {
        let i = rng.below(line.len() as u64) as usize;
        Some((i, line[i] ^ (1 << rng.below(8))))
    })
}

/// Changes one digit of a number (outside strings) of one record line.
pub fn edit_digit(dir: &Path, salt: u64) -> Option<Edited> {
    edit_record(dir, salt, |rng, line| {
        let digits = digits_outside_strings(line);
        if digits.is_empty() {
            return None;
        }
        let i = rng.pick(&digits);
        let d = line[i] - b'0';
        Some((i, b'0' + (d + 1 + rng.below(9) as u8) % 10))
    })
}

/// The positions of the ASCII digits of `line` that are not inside a JSON string.
fn digits_outside_strings(line: &[u8]) -> Vec<usize> {
    let (mut in_string, mut escaped) = (false, false);
    let mut v = Vec::new();
    for (i, &b) in line.iter().enumerate() {
        match (in_string, escaped, b) {
            (true, true, _) => escaped = false,
            (true, false, b'\\') => escaped = true,
            (_, false, b'"') => in_string = !in_string,
            (false, _, b'0'..=b'9') => v.push(i),
            _ => {}
        }
    }
    v
}
