//! CPU time counters from `/proc` (Linux only), shared by the benchmark examples that
//! report how much of the machine other processes used while they measured.

/// Busy and total jiffies of all CPUs, and this process's own user + system jiffies.
#[derive(Clone, Copy)]
pub struct CpuSnapshot {
    pub busy: u64,
    pub total: u64,
    pub own: u64,
}

impl CpuSnapshot {
    /// The counters now; `None` where `/proc` is not readable.
    pub fn take() -> Option<CpuSnapshot> {
        let stat = std::fs::read_to_string("/proc/stat").ok()?;
        let v: Vec<u64> = stat
            .lines()
            .next()?
            .split_whitespace()
            .skip(1)
            .filter_map(|w| w.parse().ok())
            .collect();
        // user nice system idle iowait irq softirq steal ...
        if v.len() < 8 {
            return None;
        }
        let busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];
        let me = std::fs::read_to_string("/proc/self/stat").ok()?;
        // The fields after the command name (which may hold spaces) start at field 3;
        // utime and stime are fields 14 and 15.
        let rest: Vec<&str> = me.rsplit_once(')')?.1.split_whitespace().collect();
        let own = rest.get(11)?.parse::<u64>().ok()? + rest.get(12)?.parse::<u64>().ok()?;
        Some(CpuSnapshot {
            busy,
            total: busy + v[3] + v[4],
            own,
        })
    }

    /// Share of the machine's CPU time used by other processes from `self` to `later`.
    pub fn others_share(&self, later: &CpuSnapshot) -> Option<f64> {
        let total = later.total.checked_sub(self.total)?;
        let busy = later.busy.checked_sub(self.busy)?;
        let own = later.own.checked_sub(self.own)?;
        (total > 0).then(|| busy.saturating_sub(own) as f64 / total as f64)
    }
}
