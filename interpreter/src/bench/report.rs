//! The figures of one benchmark case, printed as a line of text or of JSON (rigs.md field list).

use serde::Serialize;

#[derive(Serialize, Debug, Default)]
pub struct Figures {
    pub case: String,
    pub backend: String,
    pub adapter: Option<String>,
    pub threads: usize,
    pub particles: usize,
    pub bonds: Option<usize>,
    pub contacts_per_particle: Option<f64>,
    pub steps: u64,
    /// Median timed wall time [s].
    pub wall_s: f64,
    pub wall_s_min: f64,
    pub wall_s_max: f64,
    pub particle_steps_per_s: Option<f64>,
    pub bond_steps_per_s: Option<f64>,
    pub bytes_host: Option<usize>,
    pub bytes_device: Option<usize>,
    pub machine: String,
    /// Case-specific figures (e.g. the SPT's breakage force and Δt).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extra: Option<serde_json::Value>,
}

impl Figures {
    pub fn print(&self, json: bool) {
        if json {
            println!("{}", serde_json::to_string(self).expect("figures serialise"));
            return;
        }
        let per = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3e}"));
        println!(
            "{:<10} {:>8} particles {:>9} bonds  {} threads  steps {}  wall med {:.3} s (min {:.3}, max {:.3})  particle-steps/s {}  bond-steps/s {}  Z {}  bytes/particle {}",
            self.case,
            self.particles,
            self.bonds.map_or("-".into(), |b| b.to_string()),
            self.threads,
            self.steps,
            self.wall_s,
            self.wall_s_min,
            self.wall_s_max,
            per(self.particle_steps_per_s),
            per(self.bond_steps_per_s),
            self.contacts_per_particle.map_or("-".into(), |z| format!("{z:.3}")),
            self.bytes_host.map_or("-".into(), |b| format!("{:.0}", b as f64 / self.particles.max(1) as f64)),
        );
        if let Some(extra) = &self.extra {
            println!("           {extra}");
        }
    }
}

/// Median, min and max of a set of timings.
pub fn summary(mut t: Vec<f64>) -> (f64, f64, f64) {
    t.sort_by(|a, b| a.total_cmp(b));
    let n = t.len();
    let med = if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    };
    (med, t[0], t[n - 1])
}

/// A short description of the host for the report.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown cpu".into());
    format!(
        "{cpu}, {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    )
}

/// Times `args.repeats` runs of `start`, each a fresh copy with its own warm-up; returns the timed
/// wall times and the scene of the last run.
pub fn timed_runs(
    backend: &mut dyn dembpm_solver::backend::Backend,
    start: &dembpm_solver::scene::Scene,
    args: &super::BenchArgs,
) -> Result<(Vec<f64>, dembpm_solver::scene::Scene), String> {
    let mut walls = Vec::new();
    let mut last = start.clone();
    for _ in 0..args.repeats.max(1) {
        let mut s = start.clone();
        backend
            .advance(&mut s, args.warm_steps())
            .map_err(|e| e.to_string())?;
        let t0 = std::time::Instant::now();
        backend
            .advance(&mut s, args.timed_steps())
            .map_err(|e| e.to_string())?;
        walls.push(t0.elapsed().as_secs_f64());
        last = s;
    }
    Ok((walls, last))
}
