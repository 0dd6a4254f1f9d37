//! Single-particle tests on the paper's LF parameters (solver/src/rig/paper.rs), shared by the rig,
//! effect and backend tests: building one, running runs to their end on the CPU, and the plate
//! forces of a run sampled on any backend.

use dembpm_solver::agglomerate::Agglomerate;
use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::effects::Effects;
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::spt::{run_batch, SptConfig, SptRun};
use dembpm_solver::scene::{BreakRecord, Scene};

/// An SPT of `agg` in the paper's LF scene (seeded `scene_seed`) with `effects` switched on.
pub fn lf_spt(agg: &Agglomerate, effects: Effects, config: SptConfig, scene_seed: u64) -> SptRun {
    let (mut scene, materials, steel) = PaperParameters::of(PaperModel::Lf228)
        .scene(scene_seed)
        .expect("paper scene");
    scene.effects = effects;
    SptRun::new(scene, agg, &materials, steel, config).expect("SPT scene")
}

/// Runs every run to its end on the CPU, as one batch; a failed run fails the test.
pub fn finish_on_cpu(runs: &mut [SptRun]) {
    let cpu = CpuBackend::new(None).unwrap();
    let mut advance =
        |scenes: &mut [Scene], steps: u64| scenes.iter_mut().map(|s| cpu.advance(s, steps)).collect();
    for status in run_batch(runs, &mut advance, &mut |_, _| {}) {
        status.expect("the run finishes");
    }
}

/// Two numbers read from the scene and the breaks so far after each of `samples` advances of
/// `every` steps of a copy of the run's scene on `backend`, and the breaks at the end.
pub type History = (Vec<(f64, f64, usize)>, Vec<BreakRecord>);

pub fn history(
    backend: &mut dyn Backend,
    run: &SptRun,
    samples: usize,
    every: u64,
    read: impl Fn(&Scene) -> (f64, f64),
) -> History {
    let mut s = run.scene.clone();
    let h = (0..samples)
        .map(|_| {
            backend.advance(&mut s, every).expect("advances");
            let (a, b) = read(&s);
            (a, b, s.bonds.breaks.len())
        })
        .collect();
    (h, s.bonds.breaks)
}

/// [`history`] of the upper and lower plate forces.
pub fn plate_history(backend: &mut dyn Backend, run: &SptRun, samples: usize, every: u64) -> History {
    let (top, bottom) = (run.top.index(), run.bottom.index());
    history(backend, run, samples, every, |s| {
        (s.walls[top].normal_force(), s.walls[bottom].normal_force())
    })
}

/// Prints two histories of [`history`] side by side, a line per sample: `names` label the two
/// numbers read (with their units), `every` is the steps between samples.
pub fn print_histories(names: [&str; 2], cpu: &[(f64, f64, usize)], gpu: &[(f64, f64, usize)], every: u64) {
    for (k, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        println!(
            "step {:5}: {} CPU {:.6e} GPU {:.6e}, {} CPU {:.6e} GPU {:.6e}, breaks {} / {}",
            (k + 1) as u64 * every,
            names[0],
            c.0,
            g.0,
            names[1],
            c.1,
            g.1,
            c.2,
            g.2
        );
    }
}

/// The first breaks (up to five) are the same bonds at the same steps in the same modes; at least
/// one bond broke.
pub fn assert_same_first_breaks(a: &[BreakRecord], b: &[BreakRecord]) {
    let first = a.len().min(b.len()).min(5);
    assert!(first >= 1, "bonds broke within the run");
    for k in 0..first {
        assert_eq!(
            (a[k].bond, a[k].step, a[k].mode),
            (b[k].bond, b[k].step, b[k].mode),
            "break {k}"
        );
    }
}

/// The largest plate-force difference between two histories while neither had a break, as a
/// fraction of the peak force of `a`; with the peak and the number of samples compared.
pub fn worst_before_first_break(a: &[(f64, f64, usize)], b: &[(f64, f64, usize)]) -> (f64, f64, usize) {
    let peak = a.iter().map(|x| x.0.max(x.1)).fold(0.0, f64::max);
    let intact: Vec<_> = a.iter().zip(b).filter(|(x, y)| x.2 == 0 && y.2 == 0).collect();
    let worst = intact
        .iter()
        .map(|(x, y)| (x.0 - y.0).abs().max((x.1 - y.1).abs()) / peak)
        .fold(0.0, f64::max);
    (worst, peak, intact.len())
}
