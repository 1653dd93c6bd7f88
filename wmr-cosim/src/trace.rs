//! The signals of a run, and the binary form in which a master written elsewhere (the fmpy
//! harness) hands its own to `wmr-cosim --metrics` and `--write-run` on standard input:
//!
//! ```text
//! {"names": ["x", "y", ...], "points": N}\n     one line of JSON: the signal names, the count
//! N rows of 1 + names.len() f64, little-endian   time first, then the signals in name order
//! ```

use std::io::BufRead;

use crate::UsageError;

/// Every signal of every component at every communication point: columns
/// "<signal_prefix><output>" per component in order, outputs in model-variable order.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub t: Vec<f64>,
    pub names: Vec<String>,
    /// Row-major: one row of `names.len()` values per time.
    pub rows: Vec<f64>,
}

impl Trace {
    /// The values of signal `name`, or an error naming it.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, UsageError> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| UsageError(format!("the run has no signal {name:?}")))?;
        Ok(self
            .rows
            .iter()
            .skip(j)
            .step_by(self.names.len())
            .copied()
            .collect())
    }

    /// A trace in the binary form of this module's documentation; an error says what was wrong
    /// (the header, a count, a short body).
    pub fn read_from(mut input: impl BufRead) -> Result<Trace, UsageError> {
        let bad = |m: String| UsageError(format!("the signals on standard input: {m}"));
        let mut header = String::new();
        input
            .read_line(&mut header)
            .map_err(|e| bad(e.to_string()))?;
        let h: serde_json::Value = serde_json::from_str(&header)
            .map_err(|e| bad(format!("the first line is not the JSON header ({e})")))?;
        let names: Vec<String> = h
            .get("names")
            .and_then(|n| serde_json::from_value(n.clone()).ok())
            .ok_or_else(|| bad("the header has no \"names\" list of strings".into()))?;
        let points = h
            .get("points")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| bad("the header has no \"points\" count".into()))?;
        let width = names.len() + 1;
        let bytes = usize::try_from(points)
            .ok()
            .and_then(|p| p.checked_mul(width * 8))
            .ok_or_else(|| bad(format!("{points} points is too many")))?;
        let mut body = Vec::with_capacity(bytes);
        input
            .read_to_end(&mut body)
            .map_err(|e| bad(e.to_string()))?;
        if body.len() != bytes {
            return Err(bad(format!(
                "{points} points of {width} values need {bytes} bytes after the header, got {}",
                body.len()
            )));
        }
        let values: Vec<f64> = body
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("chunks of 8")))
            .collect();
        let mut t = Vec::with_capacity(points as usize);
        let mut rows = Vec::with_capacity(values.len() - points as usize);
        for row in values.chunks_exact(width) {
            t.push(row[0]);
            rows.extend_from_slice(&row[1..]);
        }
        Ok(Trace { t, names, rows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encoded(header: &str, values: &[f64]) -> Vec<u8> {
        let mut b = format!("{header}\n").into_bytes();
        for v in values {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    #[test]
    fn a_trace_is_read_as_written() {
        let input = encoded(
            r#"{"names": ["a", "b"], "points": 2}"#,
            &[0.0, 1.0, 2.0, 0.5, -0.0, f64::NAN],
        );
        let tr = Trace::read_from(input.as_slice()).unwrap();
        assert_eq!(tr.t, [0.0, 0.5]);
        assert_eq!(tr.column("a").unwrap(), [1.0, -0.0]);
        assert!(tr.column("b").unwrap()[1].is_nan());
        assert_eq!(tr.column("c").unwrap_err().0, "the run has no signal \"c\"");
    }

    #[test]
    fn a_bad_trace_is_named() {
        let cases = [
            (encoded("[1, 2]", &[]), "no \"names\" list"),
            (encoded(r#"{"names": ["a"]}"#, &[]), "no \"points\" count"),
            (encoded("not json", &[]), "not the JSON header"),
            (
                encoded(r#"{"names": ["a"], "points": 2}"#, &[0.0, 1.0, 0.5]),
                "2 points of 2 values need 32 bytes after the header, got 24",
            ),
        ];
        for (input, needle) in cases {
            let e = Trace::read_from(input.as_slice()).unwrap_err().0;
            assert!(e.contains(needle), "{e}");
        }
    }
}
