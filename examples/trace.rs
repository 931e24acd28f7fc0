use bimix::protocol::{prepare::prepare, Monitor};
use bimix::scene::Scene;
struct P;
impl Monitor for P {
    fn stage(&self, n: &str) { eprintln!("== {n}"); }
    fn tick(&self, s: u64, m: &str) { if s % 20000 == 0 { eprintln!("{s} {m}"); } }
}
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut s = Scene::default_for(a[1].parse().unwrap(), a[2].parse().unwrap(), a[3].parse().unwrap());
    s.box_.width = bimix::scene::units::Quantity::new(a[4].parse().unwrap(), "mm");
    let p = prepare(&s, 2, &P).unwrap();
    println!("{}", serde_json::to_string(&p.summary).unwrap());
}
