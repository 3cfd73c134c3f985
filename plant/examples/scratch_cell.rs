use scomber_plant::physics::params::VehicleParams;
use scomber_plant::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};
use std::f64::consts::TAU;

fn cell(p: &VehicleParams, f: f64, s_bl: f64) -> (f64, f64, f64) {
    let mut v = Vehicle::new(p).unwrap();
    v.set_fin_mode(FinDriveMode::ConstantCrankRate { crank_rate_rad_s: 0.0 });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.0 });
    let tail = v.trim_cruise(s_bl * 0.8).unwrap();
    v.set_fin_mode(FinDriveMode::ConstantCrankRate { crank_rate_rad_s: TAU * f });
    let none = PlantInput::default();
    let settle = (60.0f64).max(8.0 / f);
    v.step(&none, settle);
    let t = (40.0 * f).ceil() / f;
    let (h0, x0, y0) = (v.state().heading_rad, v.state().com_x_m, v.state().com_y_m);
    let mut len = 0.0;
    let (mut px, mut py) = (x0, y0);
    let n = 2000;
    for _ in 0..n {
        v.step(&none, t / n as f64);
        let (x, y) = (v.state().com_x_m, v.state().com_y_m);
        len += (x - px).hypot(y - py);
        px = x; py = y;
    }
    let r = (v.state().heading_rad - h0) / t;
    let sp = len / t;
    (sp / r / 0.8, sp / (s_bl * 0.8), tail)
}

fn main() {
    let mut p = VehicleParams::default_vehicle().unwrap();
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 1 && args[1] == "corrected" {
        p.model = scomber_plant::physics::model::ModelParams::profile(scomber_plant::physics::model::Profile::Corrected);
    }
    for cdl in [0.8, 1.2] {
        p.body.drag_coefficient_lateral = cdl;
        for (f, s) in [(1.0, 0.25), (0.5, 0.125), (2.0, 0.5), (0.5, 1.0), (3.0, 0.125), (1.0, 1.0), (3.0, 1.0)] {
            let (r, k, tail) = cell(&p, f, s);
            println!("cdl {cdl} f {f} V {s}: R {r:.3} BL, speed ratio {k:.3}, tail {tail:.3}");
        }
    }
}
