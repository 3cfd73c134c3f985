fn main() {
    let cfg = scomber_plant::sim_config::SimConfig::load(std::path::Path::new("configs/sim.toml"))
        .unwrap();
    let mission = scomber_daemon::mission_file::Mission::load(std::path::Path::new(
        &std::env::args().nth(1).unwrap(),
    ))
    .unwrap();
    let t = std::time::Instant::now();
    let (r, tr) =
        scomber_plant::sim::mission_run::run_mission(&cfg.lockstep_setup(), &mission, 1, |_| {})
            .unwrap();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    println!("wall {:?} samples {}", t.elapsed(), tr.samples.len());
    for s in tr.samples.iter().step_by(500) {
        println!(
            "{:.1} x={:.2} y={:.2} h={:.1} sp={:.1} fin={} fhz={:.2} thz={:.2}",
            s.time_s,
            s.x_m,
            s.y_m,
            s.heading_rad.to_degrees(),
            s.heading_setpoint_rad.to_degrees(),
            s.fin_engaged,
            s.fin_hz,
            s.tail_hz
        );
    }
}
