use seepsph::{case, cpu::CpuSolver, sim, physics::*};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut c = case::load(std::path::Path::new(&a[1])).unwrap();
    let t_end: f64 = a[2].parse().unwrap();
    if a.len() > 3 { c.resolution.dx = a[3].parse().unwrap(); }
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mut sol = CpuSolver::new(s.params, s.state);
    let p = s.params;
    let mut next = 0.0;
    while sol.time < t_end {
        sol.step(1e9).unwrap();
        if sol.time >= next {
            next += t_end / 10.0;
            let st = &sol.state;
            let h = c.water_depth();
            let (mut e2, mut n2, mut vmax, mut ymax) = (0.0f64, 0.0f64, 0.0f32, 0.0f32);
            let mut smax = 0.0f32; let mut uplift = 0.0f64; let mut ns = 0;
            for i in 0..st.len() {
                if st.kind[i] == KIND_WATER {
                    let y = st.pos[i].y as f64;
                    let pref = p.rho0_w as f64 * p.gravity as f64 * (h - y);
                    if y < h - 3.0 * c.resolution.dx { e2 += (st.pressure[i] as f64 - pref).powi(2); n2 += pref * pref; }
                    vmax = vmax.max(st.vel[i].length()); ymax = ymax.max(st.pos[i].y);
                }
                if st.kind[i] == KIND_SOIL { smax = smax.max(st.vel[i].length()); uplift += (st.pos[i].y - st.pos0[i].y) as f64; ns += 1; }
            }
            if std::env::var("BANDS").is_ok() { bands(st, &p, h); }
            if let Ok(dir) = std::env::var("DUMP") {
                let mut out = String::new();
                for i in 0..st.len() { out += &format!("{},{},{},{},{},{},{},{}\n", st.pos[i].x, st.pos[i].y, st.kind[i], st.vel[i].length(), st.pressure[i], st.pos[i].y - st.pos0[i].y, st.vel[i].x, st.vel[i].y); }
                std::fs::write(format!("{}/s{:02}.csv", dir, (sol.time / t_end * 10.0).round() as i32), out).unwrap();
            }
            println!("t={:.3} steps={} dt={:.3e} L2p={:.4} vmax_w={:.4} ytop={:.4} vmax_s={:.4} mean_dy_s={:.3e}", sol.time, sol.steps, sol.last_dt, (e2 / n2.max(1e-30)).sqrt(), vmax, ymax, smax, uplift / ns.max(1) as f64);
        }
    }
}
#[allow(dead_code)]
fn bands(st: &seepsph::state::State, p: &Params, h: f64) {
    let mut b = vec![(0.0f64, 0.0f64, 0usize); 10];
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER {
            let y = st.pos[i].y as f64;
            let k = ((y / h) * 10.0).floor().clamp(0.0, 9.0) as usize;
            let pref = p.rho0_w as f64 * p.gravity as f64 * (h - y);
            b[k].0 += st.pressure[i] as f64; b[k].1 += pref; b[k].2 += 1;
        }
    }
    for (k, v) in b.iter().enumerate() { if v.2 > 0 { print!(" [{}] {:.0}/{:.0}", k, v.0 / v.2 as f64, v.1 / v.2 as f64); } }
    println!();
}
