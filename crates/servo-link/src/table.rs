//! Trajectory tables: the CSV files `contikin trajectory --csv` writes, read back by column
//! name and checked whole before anything is played.

use crate::{Error, Result};

/// A trajectory read from a CSV file: servo angles by channel, send times, and which rows
/// the solver did not converge on.
///
/// Columns are matched **by header name**: `servo1_deg` … `servoN_deg` (one per mapped
/// channel, in tendon order, in any column order), optionally `t_s` (send time, s) and
/// `status`; `x_mm`, `y_mm`, `z_mm`, `residual_mm` and `qK_rad` are known and ignored. Any
/// other column, a duplicated one or a missing servo column is an error naming it. A UTF-8
/// byte-order mark is ignored.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryTable {
    /// Servo angles (deg) per row, tendon order.
    pub angles_deg: Vec<Vec<f64>>,
    /// The `t_s` column (s), when there is one.
    pub times_s: Option<Vec<f64>>,
    /// Rows (0 = first data row) whose `status` is not `converged`.
    pub unconverged: Vec<usize>,
}

/// Columns a trajectory file may have besides the servo angles.
const OTHER_COLUMNS: [&str; 6] = ["t_s", "x_mm", "y_mm", "z_mm", "status", "residual_mm"];

/// The number K in `prefixK suffix`, e.g. `servo3_deg` → 3.
fn numbered(name: &str, prefix: &str, suffix: &str) -> Option<usize> {
    let digits = name.strip_prefix(prefix)?.strip_suffix(suffix)?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) || digits.len() > 3 {
        return None;
    }
    digits.parse().ok()
}

fn table_error(message: String) -> Error {
    Error::Table(message)
}

impl TrajectoryTable {
    /// Reads and checks the table at `path` for `channels` mapped channels.
    pub fn read(path: &std::path::Path, channels: usize) -> Result<Self> {
        let bytes = std::fs::read(path)
            .map_err(|e| table_error(format!("cannot read {}: {e}", path.display())))?;
        Self::parse(&bytes, channels).map_err(|e| table_error(format!("{}: {e}", path.display())))
    }

    /// Parses and checks a table for `channels` mapped channels.
    ///
    /// # Examples
    /// ```
    /// use servo_link::TrajectoryTable;
    /// let t = TrajectoryTable::parse(b"t_s,servo2_deg,servo1_deg\n0,10,20\n0.5,11,21\n", 2)?;
    /// assert_eq!(t.angles_deg, [[20.0, 10.0], [21.0, 11.0]]);
    /// assert_eq!(t.times_s, Some(vec![0.0, 0.5]));
    /// let err = TrajectoryTable::parse(b"servo1_deg,servo2_deg,servo3_deg\n1,2,3\n", 2).unwrap_err();
    /// assert!(err.to_string().contains("servo3_deg"), "{err}");
    /// # Ok::<(), servo_link::Error>(())
    /// ```
    pub fn parse(text: &[u8], channels: usize) -> Result<Self> {
        let text = text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| table_error(format!("header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        if header.iter().all(String::is_empty) {
            return Err(table_error("the file is empty: no header line".into()));
        }
        let mut servo_column = vec![None; channels];
        let (mut time_column, mut status_column) = (None, None);
        for (i, name) in header.iter().enumerate() {
            if header[..i].contains(name) {
                return Err(table_error(format!("column '{name}' appears twice")));
            }
            if let Some(k) = numbered(name, "servo", "_deg") {
                if k == 0 || k > channels {
                    return Err(table_error(format!(
                        "column '{name}': {channels} channels are mapped (servo1_deg to servo{channels}_deg)"
                    )));
                }
                servo_column[k - 1] = Some(i);
            } else if name == "t_s" {
                time_column = Some(i);
            } else if name == "status" {
                status_column = Some(i);
            } else if !(OTHER_COLUMNS.contains(&name.as_str())
                || numbered(name, "q", "_rad").is_some())
            {
                let known = format!(
                    "known: {}, qK_rad, servo1_deg to servo{channels}_deg",
                    OTHER_COLUMNS.join(", ")
                );
                let nearest = OTHER_COLUMNS
                    .iter()
                    .copied()
                    .chain(["servo1_deg", "q0_rad"])
                    .map(|k| (strsim::levenshtein(name, k), k))
                    .min_by_key(|(d, _)| *d)
                    .filter(|(d, _)| *d <= (name.len() / 3).max(2))
                    .map(|(_, k)| format!("; did you mean '{k}'?"))
                    .unwrap_or_default();
                return Err(table_error(format!(
                    "unknown column '{name}' ({known}){nearest}"
                )));
            }
        }
        let missing: Vec<String> = servo_column
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_none())
            .map(|(k, _)| format!("servo{}_deg", k + 1))
            .collect();
        if !missing.is_empty() {
            return Err(table_error(format!(
                "missing column{} {} (one servoK_deg per mapped channel, K = 1 to {channels})",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", ")
            )));
        }
        let mut table = Self {
            angles_deg: Vec::new(),
            times_s: time_column.map(|_| Vec::new()),
            unconverged: Vec::new(),
        };
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len,
                    len,
                    pos,
                } => table_error(format!(
                    "line {}: {len} fields, the header has {expected_len}",
                    pos.as_ref().map_or(row + 2, |p| p.line() as usize)
                )),
                _ => table_error(format!("line {}: {e}", row + 2)),
            })?;
            let line = record.position().map_or(row + 2, |p| p.line() as usize);
            let number = |column: usize| -> Result<f64> {
                let cell = &record[column];
                cell.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        table_error(format!(
                            "line {line}: column {}: '{}' is not a finite number",
                            header[column],
                            cell.chars().take(40).collect::<String>()
                        ))
                    })
            };
            let angles = servo_column
                .iter()
                .map(|c| number(c.unwrap_or_default()))
                .collect::<Result<Vec<f64>>>()?;
            table.angles_deg.push(angles);
            if let (Some(c), Some(times)) = (time_column, table.times_s.as_mut()) {
                times.push(number(c)?);
            }
            if let Some(c) = status_column
                && &record[c] != "converged"
            {
                table.unconverged.push(row);
            }
        }
        if table.angles_deg.is_empty() {
            return Err(table_error("no data rows below the header".into()));
        }
        Ok(table)
    }

    /// Refuses a table with unconverged rows unless `allow` says the caller wants them.
    pub fn check_converged(&self, allow: bool) -> Result<()> {
        if allow || self.unconverged.is_empty() {
            return Ok(());
        }
        Err(table_error(format!(
            "{} of {} rows did not converge (rows {}); nothing was sent (allow them explicitly to play anyway)",
            self.unconverged.len(),
            self.angles_deg.len(),
            list(&self.unconverged, 10)
        )))
    }
}

/// The first `max` numbers of `values`, then "… (N more)".
pub fn list(values: &[usize], max: usize) -> String {
    let shown: Vec<String> = values.iter().take(max).map(usize::to_string).collect();
    let more = values.len().saturating_sub(max);
    if more > 0 {
        format!("{}, … ({more} more)", shown.join(", "))
    } else {
        shown.join(", ")
    }
}
