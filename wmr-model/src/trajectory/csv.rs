//! The CSV files the reference robot reads (a table of speeds, waypoints): rows of numbers.

/// The rows of CSV text from file `origin`, each with its line number: `columns` numbers a row
/// (comma separated, every one finite; `names` says what they are, for the messages), blank
/// lines and lines starting with `#` skipped, and so is a first row that is not numbers (a
/// header). An error names the file, the line and the rule.
pub fn rows<const N: usize>(
    text: &str,
    origin: &str,
    names: &str,
) -> Result<Vec<(usize, [f64; N])>, String> {
    let count = ["no", "one", "two", "three"]
        .get(N)
        .copied()
        .unwrap_or("several");
    let mut out = Vec::new();
    let mut header_allowed = true;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let numbers: Result<Vec<f64>, _> = line.split(',').map(|f| f.trim().parse()).collect();
        let Ok(row) = numbers else {
            if std::mem::take(&mut header_allowed) {
                continue;
            }
            return Err(format!(
                "{origin} line {n}: {line:?} is not {count} numbers {names}"
            ));
        };
        header_allowed = false;
        let row: [f64; N] = row.as_slice().try_into().map_err(|_| {
            format!(
                "{origin} line {n}: {} values, a row has {count}: {names}",
                row.len()
            )
        })?;
        if let Some(x) = row.iter().find(|x| !x.is_finite()) {
            return Err(format!("{origin} line {n}: {x} is not a finite number"));
        }
        out.push((n, row));
    }
    Ok(out)
}
