fn main() {
    let p = scomber_plant::params::VehicleParams::default_vehicle().unwrap();
    for v in [0.1, 0.2, 0.4, 0.8] {
        let mut row = vec![];
        for f in [0.5, 1.0, 1.5, 2.0, 3.0] {
            let s =
                scomber_plant::calibration::steady_turn_speed_m_s(&p, f, v, 30.0, 20.0).unwrap();
            row.push(format!("{:.3}", s / v));
        }
        println!("{v}: {}", row.join(", "));
    }
}
