//! The learner's CSV files (docs/design.md#learner-csv): training, queries, weights, predictions,
//! read with errors that name the file, the line and the problem.

use afford_learner::{Dataset, Posterior, Prior};
use anyhow::{Result, anyhow, bail};
use csv::StringRecord;
use std::fmt::Write as _;
use std::path::Path;

/// A CSV file read whole, whose non-blank records are then parsed one at a time (a record's
/// fields live only while it is looked at: a file of 10⁷ numbers is not held as 10⁷ strings).
struct Csv {
    file: String,
    text: String,
}

/// A record's fields with the 1-based line it starts on.
type Record = (usize, StringRecord);

impl Csv {
    /// Reads `path`; a leading UTF-8 byte-order mark (spreadsheets write one) is dropped.
    fn read(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let mut text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) => bail!("{file}: cannot read: {e}"),
        };
        if text.starts_with('\u{feff}') {
            text.drain(..'\u{feff}'.len_utf8());
        }
        Ok(Self { file, text })
    }

    /// The records in order: quoted fields (R's `write.csv` quotes its header) are unquoted,
    /// every field is trimmed of whitespace, and blank lines are skipped. Rows may differ in
    /// width: the callers check it with their own messages.
    fn records(&self) -> impl Iterator<Item = Result<Record>> + '_ {
        let bytes = self.text.as_bytes();
        let mut records = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(bytes)
            .into_records();
        // The csv crate's line of a record that follows empty lines is off, and its byte
        // offset points at the first of them: skip those, then count the newlines before.
        let (mut counted, mut line) = (0, 1);
        std::iter::from_fn(move || {
            loop {
                let record = match records.next()? {
                    Ok(record) => record,
                    Err(e) => return Some(Err(anyhow!("{}: cannot read: {e}", self.file))),
                };
                // A line of whitespace only is one empty field.
                if record.len() == 1 && record[0].is_empty() {
                    continue;
                }
                let offset = record.position().map_or(counted, |p| p.byte() as usize);
                let empty = bytes[offset..]
                    .iter()
                    .take_while(|b| matches!(b, b'\r' | b'\n'));
                let start = offset + empty.count();
                line += bytes[counted..start]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count();
                counted = start;
                return Some(Ok((line, record)));
            }
        })
    }

    /// Parses the fields of a row as finite numbers, naming the column of a bad one.
    fn numbers(&self, line: usize, fields: &StringRecord, names: &[String]) -> Result<Vec<f64>> {
        fields
            .iter()
            .zip(names)
            .map(|(field, name)| match field.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => bail!(
                    "{}:{line}: column {}: {v} is not finite",
                    self.file,
                    shown(name)
                ),
                Err(_) => bail!(
                    "{}:{line}: column {}: '{}' is not a number",
                    self.file,
                    shown(name),
                    shown(field)
                ),
            })
            .collect()
    }

    fn check_width(&self, line: usize, fields: &StringRecord, width: usize) -> Result<()> {
        if fields.len() != width {
            bail!(
                "{}:{line}: expected {width} fields (as the header), found {}",
                self.file,
                fields.len()
            );
        }
        Ok(())
    }
}

/// A field as an error shows it: on one line, a quoted field's line breaks escaped.
fn shown(field: &str) -> String {
    field.escape_debug().to_string()
}

/// `x0,…,x{d-1}` for the first `d` header fields, or an error naming the first wrong one.
fn check_feature_header(file: &str, header: &[String], d: usize) -> Result<()> {
    for (j, name) in header.iter().take(d).enumerate() {
        if *name != format!("x{j}") {
            bail!(
                "{file}:1: header field {} is '{}', expected 'x{j}'",
                j + 1,
                shown(name)
            );
        }
    }
    Ok(())
}

/// Reads a training file: header `x0,…,x{d-1},successes,failures`, one point per row, finite
/// features, counts finite and ≥ 0.
pub fn read_training(path: &Path) -> Result<Dataset> {
    let csv = Csv::read(path)?;
    let file = &csv.file;
    let mut records = csv.records();
    let Some((_, header)) = records.next().transpose()? else {
        bail!("{file}:1: missing header x0,...,x{{d-1}},successes,failures");
    };
    let header: Vec<String> = header.iter().map(str::to_string).collect();
    let width = header.len();
    if width < 3 || header[width - 2] != "successes" || header[width - 1] != "failures" {
        bail!("{file}:1: header must be x0,...,x{{d-1}},successes,failures");
    }
    let d = width - 2;
    check_feature_header(file, &header, d)?;
    let mut data = Dataset::new(d);
    for record in records {
        let (line, fields) = record?;
        csv.check_width(line, &fields, width)?;
        let values = csv.numbers(line, &fields, &header)?;
        let (s, u) = (values[d], values[d + 1]);
        for (name, v) in [("successes", s), ("failures", u)] {
            if v < 0.0 {
                bail!("{file}:{line}: column {name}: {v} is negative");
            }
        }
        data.x.extend_from_slice(&values[..d]);
        data.successes.push(s);
        data.failures.push(u);
    }
    Ok(data)
}

/// Reads a groups file: header `group`, then one label per training point (any text), `n`
/// rows; returns each row's group as the index of its label's first appearance.
pub fn read_groups(path: &Path, n: usize) -> Result<Vec<usize>> {
    let csv = Csv::read(path)?;
    let file = &csv.file;
    let mut records = csv.records();
    match records.next().transpose()? {
        Some((_, header)) if header.len() == 1 && &header[0] == "group" => {}
        _ => bail!("{file}:1: header must be group"),
    }
    let mut labels: Vec<String> = Vec::new();
    let mut groups = Vec::new();
    for record in records {
        let (line, fields) = record?;
        csv.check_width(line, &fields, 1)?;
        let label = &fields[0];
        let index = match labels.iter().position(|l| l == label) {
            Some(index) => index,
            None => {
                labels.push(label.to_string());
                labels.len() - 1
            }
        };
        groups.push(index);
    }
    if groups.len() != n {
        bail!("{file}: {} groups for {n} training rows", groups.len());
    }
    Ok(groups)
}

/// Reads a query file: header `x0,…,x{d-1}` with `d = expected_d`, finite values; returns the
/// row-major values.
pub fn read_queries(path: &Path, expected_d: usize) -> Result<Vec<f64>> {
    let csv = Csv::read(path)?;
    let file = &csv.file;
    let mut records = csv.records();
    let Some((_, header)) = records.next().transpose()? else {
        bail!("{file}:1: missing header x0,...,x{{d-1}}");
    };
    let header: Vec<String> = header.iter().map(str::to_string).collect();
    check_feature_header(file, &header, header.len())?;
    if header.len() != expected_d {
        bail!(
            "{file}:1: the header has {} features, the model has {expected_d}",
            header.len()
        );
    }
    let mut xs = Vec::new();
    for record in records {
        let (line, fields) = record?;
        csv.check_width(line, &fields, expected_d)?;
        xs.extend(csv.numbers(line, &fields, &header)?);
    }
    Ok(xs)
}

/// Reads a weights file: one row of d finite numbers ≥ 0, after an optional header row.
pub fn read_weights(path: &Path, d: usize) -> Result<Vec<f64>> {
    let csv = Csv::read(path)?;
    let file = &csv.file;
    let mut rows = csv.records();
    let Some(mut first) = rows.next().transpose()? else {
        bail!("{file}:1: empty; expected one row of {d} weights");
    };
    let is_header = first.1.iter().any(|f| f.parse::<f64>().is_err());
    if is_header {
        first = match rows.next().transpose()? {
            Some(row) => row,
            None => bail!("{file}:{}: header but no row of weights", first.0),
        };
    }
    let (line, fields) = &first;
    if fields.len() != d {
        bail!(
            "{file}:{line}: expected {d} weights (one per feature), found {}",
            fields.len()
        );
    }
    let names: Vec<String> = (0..d).map(|j| format!("w{j}")).collect();
    let weights = csv.numbers(*line, fields, &names)?;
    if let Some(j) = weights
        .iter()
        .position(|w| !(0.0..=afford_learner::MAX_MAGNITUDE).contains(w))
    {
        bail!(
            "{file}:{line}: weight {j} is {:e}; weights must be in [0, 1e100]",
            weights[j]
        );
    }
    if let Some((extra, _)) = rows.next().transpose()? {
        bail!("{file}:{extra}: expected a single row of weights");
    }
    Ok(weights)
}

/// Parses `--prior A,B` into a checked prior.
pub fn parse_prior(text: &str) -> Result<Prior> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let values: Vec<f64> = parts.iter().filter_map(|p| p.parse().ok()).collect();
    match values[..] {
        [alpha, beta] if parts.len() == 2 => match Prior::new(alpha, beta) {
            Ok(prior) => Ok(prior),
            Err(_) => bail!("--prior {text}: both shapes must be positive and finite"),
        },
        _ => bail!("--prior {text}: expected two numbers A,B"),
    }
}

/// The predictions file: `alpha,beta,mean,var`, shortest round-trip numbers.
pub fn predictions_csv(posteriors: &[Posterior]) -> String {
    let mut out = String::from("alpha,beta,mean,var\n");
    for p in posteriors {
        // Writing to a String cannot fail.
        let _ = writeln!(out, "{},{},{},{}", p.alpha, p.beta, p.mean(), p.variance());
    }
    out
}

/// A training file of `data` (header `x0,…,successes,failures`), shortest round-trip numbers.
pub fn training_csv(data: &Dataset) -> String {
    let mut out = String::new();
    let names: Vec<String> = (0..data.d).map(|j| format!("x{j}")).collect();
    let _ = writeln!(out, "{},successes,failures", names.join(","));
    for i in 0..data.n() {
        for v in data.row(i) {
            let _ = write!(out, "{v},");
        }
        let _ = writeln!(out, "{},{}", data.successes[i], data.failures[i]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write a test file");
        path
    }

    /// The bits of a dataset, so that equal reads mean equal numbers to the last bit.
    fn bits(data: &Dataset) -> (usize, Vec<u64>) {
        let values = data.x.iter().chain(&data.successes).chain(&data.failures);
        (data.d, values.map(|v| v.to_bits()).collect())
    }

    const ROWS: &str = "0.1,-0,1,0\n2.2250738585072014e-308, 1e-310 ,0.5,2\n";

    /// A regression test (found by the parser property tests): a quoted header field left
    /// open runs over the following lines, and the error showing it spanned them too.
    #[test]
    fn a_field_with_line_breaks_is_shown_on_one_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(
            dir.path(),
            "q.csv",
            "x0,x1,\"uccesses,failures\n0.5,1.5,1,0\n",
        );
        let error = read_queries(&path, 2).unwrap_err().to_string();
        assert!(!error.contains('\n'), "{error}");
        assert!(
            error.contains("header field 3 is 'uccesses,failures\\n0.5,1.5,1,0"),
            "{error}"
        );
    }

    #[test]
    fn spreadsheet_and_r_files_read_like_plain_ones() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let plain = read_training(&write(
            d,
            "plain.csv",
            &format!("x0,x1,successes,failures\n{ROWS}"),
        ))
        .unwrap();
        assert_eq!(plain.n(), 2);
        let expected: Vec<u64> = ["0.1", "-0", "2.2250738585072014e-308", "1e-310"]
            .iter()
            .map(|s| s.parse::<f64>().unwrap().to_bits())
            .collect();
        assert_eq!(bits(&plain).1[..4], expected[..]);
        let bom = format!(
            "\u{feff}x0,x1,successes,failures\r\n{}",
            ROWS.replace('\n', "\r\n")
        );
        let r_style = format!("\"x0\",\"x1\",\"successes\",\"failures\"\n{ROWS}");
        let both = format!("\u{feff}{r_style}");
        for (name, text) in [("bom.csv", bom), ("r.csv", r_style), ("both.csv", both)] {
            let read = read_training(&write(d, name, &text)).unwrap();
            assert_eq!(bits(&read), bits(&plain), "{name}");
        }
        let queries = write(d, "q.csv", "\u{feff}\"x0\",\"x1\"\n0.5,1\n");
        assert_eq!(read_queries(&queries, 2).unwrap(), vec![0.5, 1.0]);
        let weights = write(d, "w.csv", "\u{feff}\"w0\",\"w1\"\n0.25,0\n");
        assert_eq!(read_weights(&weights, 2).unwrap(), vec![0.25, 0.0]);
    }

    #[test]
    fn a_bad_number_names_the_file_and_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let text = "\u{feff}\"x0\",\"x1\",\"successes\",\"failures\"\n1,2,1,0\n\n  \n1,abc,1,0\n";
        let path = write(dir.path(), "bad.csv", text);
        let message = read_training(&path).unwrap_err().to_string();
        assert_eq!(
            message,
            format!("{}:5: column x1: 'abc' is not a number", path.display())
        );
    }

    #[test]
    fn records_are_numbered_by_their_line_in_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let texts = [
            "x0,x1\n0,0\n\n0\n",
            "\n\nx0\r\n\r\n1\r\n  \r\n2",
            "a\n\n\n\nb\n\nc\n\n",
            "\u{feff}\"x\",\"y\"\n\n1,2\n\n\n3,4",
        ];
        for text in texts {
            let csv = Csv::read(&write(dir.path(), "lines.csv", text)).unwrap();
            let records = csv.records().map(|record| record.unwrap().0);
            let numbers: Vec<usize> = records.collect();
            let non_blank = text.lines().enumerate();
            let non_blank = non_blank.filter(|(_, line)| !line.trim().is_empty());
            let expected: Vec<usize> = non_blank.map(|(i, _)| i + 1).collect();
            assert_eq!(numbers, expected, "{text:?}");
        }
        let path = write(dir.path(), "ragged.csv", texts[0]);
        let message = read_queries(&path, 2).unwrap_err().to_string();
        assert!(
            message.ends_with("ragged.csv:4: expected 2 fields (as the header), found 1"),
            "{message}"
        );
    }
}
