// Compare bimix with a YADE probe run: cargo run --release --example traj EXPORT_SCENE_TOML BODIES_CSV STEPS
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let s = bimix::scene::Scene::from_toml(&std::fs::read_to_string(&a[1]).unwrap()).unwrap();
    let steps: u64 = a[3].parse().unwrap();
    let mut sim = bimix::protocol::build::build::<bimix::dim::D2>(&s).unwrap();
    sim.run(steps).unwrap();
    let mut r = csv::Reader::from_path(&a[2]).unwrap();
    let mut worst: f64 = 0.0;
    let mut wi = 0;
    for (k, rec) in r.records().enumerate() {
        let y: Vec<f64> = rec.unwrap().iter().map(|v| v.parse().unwrap()).collect();
        let p = sim.particles.pos[k];
        let d = ((y[4] - p.x).powi(2) + (y[5] - p.y).powi(2)).sqrt();
        if d > worst { worst = d; wi = k; }
    }
    println!("{steps}: contacts {} worst {worst:.3e} (particle {wi}, y {:.4e})", sim.contacts().len(), sim.particles.pos[wi].y);
}
