//! Benchmark of the 20-cell manoeuvring-map sweep: single-threaded against parallel
//! (std::thread::scope), reported as wall time and simulated seconds per wall second.
//!
//! Run: `cargo bench -p scomber-plant --bench sweep`. The single-threaded run is the baseline
//! measured in the same process; the parallel speed-up is printed as a ratio to it.

use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::studies::sweep::{self, PAPER_MOTOR_HZ, PAPER_SPEED_BL_S, SweepSettings};

fn sweep_once(p: &VehicleParams, threads: usize) -> f64 {
    let cells = sweep::run_sweep(
        p,
        &PAPER_MOTOR_HZ,
        &PAPER_SPEED_BL_S,
        &SweepSettings::default(),
        threads,
    )
    .expect("sweep");
    cells.iter().map(|c| c.simulated_s).sum()
}

fn bench_sweep(c: &mut Criterion) {
    let p = match VehicleParams::default_vehicle() {
        Ok(p) => p,
        Err(e) => panic!("default vehicle: {e}"),
    };
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .max(2);
    // One explicit pass of each for the simulated-seconds-per-wall-second report.
    let t = Instant::now();
    let sim_s = sweep_once(&p, 1);
    let single_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    sweep_once(&p, threads);
    let parallel_s = t.elapsed().as_secs_f64();
    eprintln!(
        "sweep: {sim_s:.0} s simulated; 1 thread {single_s:.3} s wall ({:.0} sim-s/wall-s); \
         {threads} threads {parallel_s:.3} s wall ({:.0} sim-s/wall-s), speed-up {:.2}x",
        sim_s / single_s,
        sim_s / parallel_s,
        single_s / parallel_s
    );
    let mut group = c.benchmark_group("sweep_20_cells");
    group.sample_size(10);
    group.bench_function("single_thread", |b| b.iter(|| sweep_once(&p, 1)));
    group.bench_function(format!("{threads}_threads"), |b| {
        b.iter(|| sweep_once(&p, threads))
    });
    group.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
