use seepsph::{case, cpu::CpuSolver, sim, physics::*};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut c = case::load(std::path::Path::new(&a[1])).unwrap();
    if a.len() > 2 { c.resolution.dx = a[2].parse().unwrap(); }
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let l = 0.146f64;
    let mut sol = CpuSolver::new(s.params, s.state);
    let refd: Vec<(f64, f64)> = std::fs::read_to_string("../shared/reference/dam_break_koshizuka_oka_1996.csv").unwrap().lines().filter(|l| !l.starts_with('#') && !l.starts_with('t')).map(|l| { let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect(); (v[0], v[1]) }).collect();
    let ts = (2.0 * 9.81 / l).sqrt();
    for (tstar, z) in refd {
        let t = tstar / ts;
        while sol.time < t - 1e-9 { sol.step(t - sol.time).unwrap(); }
        let st = &sol.state;
        let front = (0..st.len()).filter(|&i| st.kind[i] == KIND_WATER).map(|i| st.pos[i].x as f64).fold(0.0, f64::max) + 0.5 * c.resolution.dx;
        println!("T*={:.3} Z/L sim={:.3} ref={:.3} err={:+.1}%", tstar, front / l, z, (front / l / z - 1.0) * 100.0);
    }
}
