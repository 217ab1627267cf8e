//! The CSV files of `selftrig run --out DIR` (`summary.csv`, `runs.csv`, one trajectory file per
//! run) and the writer every CSV of the crate goes through ([`csv_writer`]: to memory with
//! [`write_records`], to a file with [`write_records_to`] or record by record).
//!
//! Quoting is the `csv` crate's, by RFC 4180: a field is quoted when it contains a comma, a
//! double quote (doubled inside), a line feed or a carriage return; records end with `\n`.
//! Numbers are written in Rust's `{:e}` notation (`1.5e-3`), which reads back to the same
//! `f64`; an absent value (no interval without sampling) is an empty field.

use super::summarize;
use crate::batch::StrategyRuns;

/// Writes the records (the header first) as CSV text.
///
/// # Panics
///
/// If the records do not all have the same number of fields (a bug of the caller: every
/// exporter builds its records from one header).
pub fn write_records<R>(records: impl IntoIterator<Item = R>) -> String
where
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut bytes = Vec::new();
    write_records_to(&mut bytes, records).expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

/// The one CSV writer configuration of the crate (RFC 4180 quoting, records ending in `\n`).
pub fn csv_writer<W: std::io::Write>(out: W) -> ::csv::Writer<W> {
    ::csv::WriterBuilder::new().terminator(::csv::Terminator::Any(b'\n')).from_writer(out)
}

/// Writes the records (the header first) as CSV into `out`, the same bytes as
/// [`write_records`]; an error of `out` is returned.
///
/// # Panics
///
/// As [`write_records`], on records of different lengths.
pub fn write_records_to<W, R>(out: W, records: impl IntoIterator<Item = R>) -> std::io::Result<()>
where
    W: std::io::Write,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut w = csv_writer(out);
    for r in records {
        w.write_record(r).map_err(csv_io)?;
    }
    w.flush()
}

/// The I/O error inside a CSV error.
///
/// # Panics
///
/// On a CSV error that is not an I/O error: records of different lengths (a bug of the
/// caller; the writer has no other error).
pub fn csv_io(e: ::csv::Error) -> std::io::Error {
    match e.into_kind() {
        ::csv::ErrorKind::Io(e) => e,
        other => panic!("CSV records of one file have the same number of fields: {other:?}"),
    }
}

/// A number in `{:e}` notation.
pub fn sci(v: f64) -> String {
    format!("{v:e}")
}

/// [`sci`], or an empty field for `None`.
pub fn sci_opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, sci)
}

/// The swept parameters' names (none without `[sweep]`).
fn parameter_names(results: &[StrategyRuns]) -> Vec<String> {
    results.first().map_or_else(Vec::new, |s| s.case.1.iter().map(|(n, _)| n.clone()).collect())
}

/// Whether some strategy is a `region-table` one: its CSV files then have a last column
/// `fallback_updates` (empty for the other strategies).
fn with_fallback(results: &[StrategyRuns]) -> bool {
    results.iter().any(|s| s.kind == crate::scenario::StrategyKind::RegionTable)
}

/// Whether some strategy is a `dynamic` one: `runs.csv` then has a column `eta` (each run's
/// final `eta`, empty for the other strategies).
fn with_eta(results: &[StrategyRuns]) -> bool {
    results.iter().any(|s| s.kind == crate::scenario::StrategyKind::Dynamic)
}

/// Whether the scenario has a network: its CSV files then end with [`PACKET_COLUMNS`].
fn with_packets(results: &[StrategyRuns]) -> bool {
    results.iter().any(|s| s.networked)
}

/// The last columns of the CSV files of a scenario with a network.
pub const PACKET_COLUMNS: [&str; 4] = ["packets_sent", "packets_lost", "packets_stale", "max_delay"];

/// `summary.csv`: one row per strategy (and parameter case of a `[sweep]`, whose values are
/// the columns after `kind`). Means (`cost_mean`, `updates_mean`, `mean_interval`) are over
/// the `ok` runs (column `ok`), empty when none ended `ok`; extremes over all runs. With a
/// `region-table` strategy, a column `fallback_updates` (over all its runs); on a network,
/// last columns `packets_sent`, `packets_lost`, `packets_stale` (over all runs) and
/// `max_delay` [s].
pub fn summary_csv(results: &[StrategyRuns]) -> String {
    let fallback = with_fallback(results);
    let packets = with_packets(results);
    let mut header = vec!["strategy".to_string(), "kind".to_string()];
    header.extend(parameter_names(results));
    header.extend(["cost_mean", "updates_mean", "mean_interval", "min_interval", "max_interval", "max_deviation", "ok", "runs"].map(String::from));
    if fallback {
        header.push("fallback_updates".to_string());
    }
    if packets {
        header.extend(PACKET_COLUMNS.map(String::from));
    }
    let rows = results.iter().map(summarize).map(|m| {
        let mut row = vec![m.name, m.kind];
        row.extend(m.parameters.iter().map(|(_, v)| sci(*v)));
        row.extend([
            sci_opt(m.cost_mean),
            sci_opt(m.updates_mean),
            sci_opt(m.mean_interval),
            sci_opt(m.min_interval),
            sci_opt(m.max_interval),
            sci(m.max_deviation),
            m.ok.to_string(),
            m.runs.to_string(),
        ]);
        if fallback {
            row.push(m.fallback_updates.map_or_else(String::new, |f| f.to_string()));
        }
        if packets {
            let p = m.packets.unwrap_or_default();
            row.extend([p.sent.to_string(), p.lost.to_string(), p.stale.to_string(), sci(p.max_delay)]);
        }
        row
    });
    write_records(std::iter::once(header).chain(rows))
}

/// `runs.csv`: one row per run; state columns named after the states; with a `[sweep]`, the
/// swept parameters' values after `strategy`; with a `region-table` strategy, a column
/// `fallback_updates`; with a `dynamic` strategy, a column `eta` (its final value, empty for
/// the other strategies); on a network, last columns `packets_sent`, `packets_lost`,
/// `packets_stale` and `max_delay` [s].
pub fn runs_csv(results: &[StrategyRuns], states: &[String]) -> String {
    let fallback = with_fallback(results);
    let eta = with_eta(results);
    let packets = with_packets(results);
    let mut header = vec!["strategy".to_string()];
    header.extend(parameter_names(results));
    header.push("run".to_string());
    header.extend(states.iter().map(|s| format!("{s}_0")));
    header.extend(["cost", "updates", "mean_interval", "min_interval", "max_interval", "max_deviation"].map(String::from));
    header.extend(states.iter().map(|s| format!("{s}_final")));
    header.extend(["status", "t_end"].map(String::from));
    if fallback {
        header.push("fallback_updates".to_string());
    }
    if eta {
        header.push("eta".to_string());
    }
    if packets {
        header.extend(PACKET_COLUMNS.map(String::from));
    }
    let rows = results.iter().flat_map(|s| {
        s.runs.iter().enumerate().map(|(i, r)| {
            let mut row = vec![s.name.clone()];
            row.extend(s.case.1.iter().map(|(_, v)| sci(*v)));
            row.push(i.to_string());
            row.extend(r.x0.iter().copied().map(sci));
            row.extend([sci(r.cost), r.updates.to_string(), sci_opt(r.mean_interval), sci_opt(r.min_interval), sci_opt(r.max_interval), sci(r.max_deviation)]);
            row.extend(r.final_state.iter().copied().map(sci));
            row.extend([r.status.word().to_string(), sci(r.t_end)]);
            if fallback {
                let region = s.kind == crate::scenario::StrategyKind::RegionTable;
                row.push(if region { r.fallback_updates.to_string() } else { String::new() });
            }
            if eta {
                row.push(sci_opt(r.eta));
            }
            if packets {
                row.extend([r.packets_sent.to_string(), r.packets_lost.to_string(), r.packets_stale.to_string(), sci(r.max_delay)]);
            }
            row
        })
    });
    write_records(std::iter::once(header).chain(rows))
}

/// The header of a trajectory CSV: `t` and the states (and `eta` last, for a `dynamic`
/// strategy: [`sample_record`]'s `eta`).
pub fn samples_header(states: &[String], eta: bool) -> Vec<String> {
    let eta = eta.then(|| "eta".to_string());
    std::iter::once("t".to_string()).chain(states.iter().cloned()).chain(eta).collect()
}

/// One record of a trajectory CSV: `t_k` and `x_k` (and `eta(t_k)` of a `dynamic` strategy).
pub fn sample_record(t: f64, x: &[f64], eta: Option<f64>) -> Vec<String> {
    std::iter::once(sci(t)).chain(x.iter().copied().map(sci)).chain(eta.map(sci)).collect()
}

/// One trajectory CSV: `t` and the sampled states at every sampling instant.
pub fn samples_csv(samples: &[(f64, Vec<f64>)], states: &[String]) -> String {
    let rows = samples.iter().map(|(t, x)| sample_record(*t, x, None));
    write_records(std::iter::once(samples_header(states, false)).chain(rows))
}

/// The records of one grid CSV, the header first: `t`, the states and the inputs at every
/// grid point ([`crate::sim::GridRecorder`]).
pub fn grid_records<'a>(grid: &'a crate::sim::Grid, states: &[String], inputs: &[String]) -> impl Iterator<Item = Vec<String>> + 'a {
    let header: Vec<String> = std::iter::once("t".to_string()).chain(states.iter().cloned()).chain(inputs.iter().cloned()).collect();
    let (n, m) = (states.len(), inputs.len());
    let rows = grid.t.iter().enumerate().map(move |(j, t)| {
        let x = &grid.x[j * n..(j + 1) * n];
        let u = &grid.u[j * m..(j + 1) * m];
        std::iter::once(sci(*t)).chain(x.iter().chain(u).copied().map(sci)).collect::<Vec<_>>()
    });
    std::iter::once(header).chain(rows)
}

/// One grid CSV: `t`, the states and the inputs at every grid point
/// ([`crate::sim::GridRecorder`]).
pub fn grid_csv(grid: &crate::sim::Grid, states: &[String], inputs: &[String]) -> String {
    write_records(grid_records(grid, states, inputs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_by_rfc_4180() {
        let text = write_records([
            vec!["name", "value"],
            vec!["robust, tight", "1"],
            vec!["say \"hi\"", "2"],
            vec!["two\nlines", "3"],
            vec!["carriage\rreturn", "4"],
            vec![" plain ", "5"],
        ]);
        assert_eq!(text, "name,value\n\"robust, tight\",1\n\"say \"\"hi\"\"\",2\n\"two\nlines\",3\n\"carriage\rreturn\",4\n plain ,5\n");
    }

    #[test]
    fn absent_values_are_empty_fields() {
        assert_eq!(write_records([vec![sci(1.5e-3), sci_opt(None), sci_opt(Some(2.0))]]), "1.5e-3,,2e0\n");
    }
}
