//! The acceleration-samples CSV that `hodyn fit` reads: header `t,<joint>,<joint>,…`, then one
//! row per sample, time in seconds (strictly increasing) and one acceleration per joint.
//!
//! Lives in the library (not the CLI) so the fuzz target `fit_csv` exercises the very code the
//! binary runs. Every error names file:line:column (1-based; the header is line 1).

use std::fmt;
use std::io::Read;
use std::path::Path;

/// The samples of a CSV file, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// Joint names from the header, in column order.
    pub names: Vec<String>,
    /// Sample times (s), strictly increasing.
    pub times: Vec<f64>,
    /// `accelerations[joint][sample]`.
    pub accelerations: Vec<Vec<f64>>,
    /// The line of the last row read (1 when there are only the header), for messages about the
    /// file as a whole.
    pub last_line: u64,
}

/// Which column a value came from, as messages name it.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    Time,
    Joint(String),
}

impl fmt::Display for Column {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Column::Time => write!(f, "time t"),
            Column::Joint(name) => write!(f, "acceleration of joint \"{name}\""),
        }
    }
}

/// Why a samples CSV could not be read; every variant names the file and, where there is one,
/// the line and column.
#[derive(Debug, thiserror::Error)]
pub enum SamplesCsvError {
    #[error("{file}: cannot read: {reason}")]
    Open { file: String, reason: String },
    #[error("{file}:{line}:{column}: {reason}")]
    Csv {
        file: String,
        line: u64,
        column: usize,
        reason: String,
    },
    #[error("{file}:1:1: empty file: expected a header t,<joint>,...")]
    EmptyFile { file: String },
    #[error(
        "{file}:1:1: first header column is \"{found}\", expected \"t\" (time in seconds): the header is t,<joint>,..."
    )]
    HeaderNotTime { file: String, found: String },
    #[error(
        "{file}:1:2: header has no joint columns: expected t,<joint>,... with one acceleration column per joint"
    )]
    NoJointColumns { file: String },
    #[error("{file}:1:{column}: empty joint name in the header")]
    EmptyJointName { file: String, column: usize },
    #[error("{file}:1:{column}: joint \"{name}\" appears twice in the header")]
    DuplicateJoint {
        file: String,
        column: usize,
        name: String,
    },
    #[error(
        "{file}:{line}:{column}: row has {fields} fields, the header has {expected} (t and {joints} joints): every row needs a time and one acceleration per joint"
    )]
    RowLength {
        file: String,
        line: u64,
        column: usize,
        fields: usize,
        expected: usize,
        joints: usize,
    },
    #[error("{file}:{line}:{column}: {what} \"{field}\" is not a number")]
    NotANumber {
        file: String,
        line: u64,
        column: usize,
        what: Column,
        field: String,
    },
    #[error("{file}:{line}:{column}: {what} is NaN")]
    NaN {
        file: String,
        line: u64,
        column: usize,
        what: Column,
    },
    #[error("{file}:{line}:{column}: {what} is infinite")]
    Infinite {
        file: String,
        line: u64,
        column: usize,
        what: Column,
    },
    #[error(
        "{file}:{line}:1: t = {value} {} t = {previous} of line {previous_line}: times must strictly increase (sort the rows, drop duplicates)",
        if value == previous { "duplicates" } else { "is before" }
    )]
    TimeNotIncreasing {
        file: String,
        line: u64,
        value: f64,
        previous: f64,
        previous_line: u64,
    },
}

/// Reads the samples CSV at `path`.
pub fn read_path(path: &Path) -> Result<Samples, SamplesCsvError> {
    let file = path.display().to_string();
    let reader = std::fs::File::open(path).map_err(|e| SamplesCsvError::Open {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    parse(reader, &file)
}

/// Parses samples CSV from `input`; `file` is only used in messages.
pub fn parse<R: Read>(input: R, file: &str) -> Result<Samples, SamplesCsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(input);
    let mut records = reader.records();
    let header = match records.next() {
        None => {
            return Err(SamplesCsvError::EmptyFile {
                file: file.to_owned(),
            });
        }
        Some(record) => record.map_err(|e| csv_error(file, &e))?,
    };
    // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first name.
    let first = header
        .get(0)
        .map(|f| f.trim_start_matches('\u{feff}').trim());
    if first != Some("t") {
        return Err(SamplesCsvError::HeaderNotTime {
            file: file.to_owned(),
            found: header.get(0).unwrap_or("").to_owned(),
        });
    }
    if header.len() < 2 {
        return Err(SamplesCsvError::NoJointColumns {
            file: file.to_owned(),
        });
    }
    let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(SamplesCsvError::EmptyJointName {
                file: file.to_owned(),
                column: i + 2,
            });
        }
        if names[..i].contains(name) {
            return Err(SamplesCsvError::DuplicateJoint {
                file: file.to_owned(),
                column: i + 2,
                name: name.clone(),
            });
        }
    }
    let mut samples = Samples {
        accelerations: vec![Vec::new(); names.len()],
        names,
        times: Vec::new(),
        last_line: 1,
    };
    let mut previous: Option<(f64, u64)> = None;
    for record in records {
        let record = record.map_err(|e| csv_error(file, &e))?;
        let line = record.position().map_or(0, |p| p.line());
        samples.last_line = line;
        let expected = samples.names.len() + 1;
        if record.len() != expected {
            return Err(SamplesCsvError::RowLength {
                file: file.to_owned(),
                line,
                column: record.len().min(expected) + 1,
                fields: record.len(),
                expected,
                joints: samples.names.len(),
            });
        }
        for (column, field) in record.iter().enumerate() {
            let what = || match column {
                0 => Column::Time,
                _ => Column::Joint(samples.names[column - 1].clone()),
            };
            let value: f64 = field.parse().map_err(|_| SamplesCsvError::NotANumber {
                file: file.to_owned(),
                line,
                column: column + 1,
                what: what(),
                field: field.to_owned(),
            })?;
            if value.is_nan() {
                return Err(SamplesCsvError::NaN {
                    file: file.to_owned(),
                    line,
                    column: column + 1,
                    what: what(),
                });
            }
            if value.is_infinite() {
                return Err(SamplesCsvError::Infinite {
                    file: file.to_owned(),
                    line,
                    column: column + 1,
                    what: what(),
                });
            }
            if column == 0 {
                if let Some((previous, previous_line)) = previous
                    && value <= previous
                {
                    return Err(SamplesCsvError::TimeNotIncreasing {
                        file: file.to_owned(),
                        line,
                        value,
                        previous,
                        previous_line,
                    });
                }
                previous = Some((value, line));
                samples.times.push(value);
            } else {
                samples.accelerations[column - 1].push(value);
            }
        }
    }
    Ok(samples)
}

fn csv_reason(error: &csv::Error) -> String {
    match error.kind() {
        csv::ErrorKind::Io(e) => e.to_string(),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".to_string(),
        _ => error.to_string(),
    }
}

fn csv_error(file: &str, error: &csv::Error) -> SamplesCsvError {
    let (line, column) = match error.kind() {
        csv::ErrorKind::Utf8 { pos, err } => {
            (pos.as_ref().map_or(0, |p| p.line()), err.field() + 1)
        }
        _ => (error.position().map_or(0, |p| p.line()), 1),
    };
    SamplesCsvError::Csv {
        file: file.to_owned(),
        line,
        column,
        reason: csv_reason(error),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_text(text: &str) -> Result<Samples, SamplesCsvError> {
        parse(text.as_bytes(), "s.csv")
    }

    #[test]
    fn reads_columns_in_order() {
        let samples = parse_text("\u{feff}t, a ,b\n0,1,2\n0.5,3,4\n").unwrap();
        assert_eq!(samples.names, ["a", "b"]);
        assert_eq!(samples.times, [0.0, 0.5]);
        assert_eq!(samples.accelerations, [vec![1.0, 3.0], vec![2.0, 4.0]]);
        assert_eq!(samples.last_line, 3);
    }

    #[test]
    fn header_only_is_zero_samples_on_line_1() {
        let samples = parse_text("t,a\n").unwrap();
        assert!(samples.times.is_empty());
        assert_eq!(samples.last_line, 1);
    }

    /// The exact texts `hodyn fit` printed before the reader moved here (tests/cli_fit.rs
    /// checks the binary end to end; these pin the cases it has no fixture for).
    #[test]
    fn messages_name_file_line_and_column() {
        let cases = [
            ("", "s.csv:1:1: empty file: expected a header t,<joint>,..."),
            ("t,a,,b\n", "s.csv:1:3: empty joint name in the header"),
            (
                "t,a,a\n",
                "s.csv:1:3: joint \"a\" appears twice in the header",
            ),
            (
                "t,a\n1,2\n\"x,3\n",
                "s.csv:3:2: row has 1 fields, the header has 2 (t and 1 joints): every row needs a time and one acceleration per joint",
            ),
            (
                "t,a\n1,2\n1,3\n",
                "s.csv:3:1: t = 1 duplicates t = 1 of line 2",
            ),
            ("t,a\nnan,2\n", "s.csv:2:1: time t is NaN"),
        ];
        for (text, expected) in cases {
            let message = parse_text(text).unwrap_err().to_string();
            assert!(message.starts_with(expected), "{text:?}: {message}");
        }
        let message = parse(&b"t,a\n1,2\n\xff,3\n"[..], "s.csv")
            .unwrap_err()
            .to_string();
        assert_eq!(message, "s.csv:3:1: not valid UTF-8 text");
    }
}
