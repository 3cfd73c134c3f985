fn main() {
    let cfg = scomber_plant::sim_config::SimConfig::load(std::path::Path::new("configs/sim.toml"))
        .unwrap();
    let h: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let v: f64 = std::env::args().nth(2).unwrap().parse().unwrap();
    let t = std::time::Instant::now();
    let r = scomber_plant::sim::step_response::run_step(&cfg.lockstep_setup(), h, v, 60.0).unwrap();
    println!("{}", serde_json::to_string(&r).unwrap());
    println!("wall {:?}", t.elapsed());
}
