//! Plain-text reports: number formatting and the per-stage timing table.

use std::io::Write;
use std::time::{Duration, Instant};

/// Wall time of each named stage, printed as a table at the end of a command.
#[derive(Debug, Default)]
pub struct Timings {
    stages: Vec<(String, Duration)>,
}

impl Timings {
    /// Runs `f` as stage `name` and records its wall time.
    pub fn time<T>(&mut self, name: &str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let v = f();
        self.stages.push((name.to_string(), t.elapsed()));
        v
    }

    /// Records a stage timed elsewhere.
    pub fn push(&mut self, name: &str, d: Duration) {
        self.stages.push((name.to_string(), d));
    }

    /// The stages recorded so far, in order.
    pub fn stages(&self) -> &[(String, Duration)] {
        &self.stages
    }

    /// Prints the table.
    pub fn print(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let total: Duration = self.stages.iter().map(|s| s.1).sum();
        writeln!(w, "{:<20} {:>10}", "stage", "seconds")?;
        for (n, d) in &self.stages {
            writeln!(w, "{:<20} {:>10.3}", n, d.as_secs_f64())?;
        }
        writeln!(w, "{:<20} {:>10.3}", "total", total.as_secs_f64())
    }
}

/// Peak resident memory of this process in MiB (Linux `VmHWM`), when known.
pub fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// An integer with thousands separators: `362,272`.
pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A coordinate triple with 6 decimals.
pub fn triple(v: [f64; 3]) -> String {
    format!("{:.6} {:.6} {:.6}", v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_separators() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(362272), "362,272");
        assert_eq!(thousands(1234567), "1,234,567");
    }
}
