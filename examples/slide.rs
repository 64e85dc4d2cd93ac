use seepsph::{case, cpu::CpuSolver, sim, physics::*};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut c = case::parse(&std::fs::read_to_string(&a[1]).unwrap(), "x").unwrap();
    c.soil.as_mut().unwrap().regions = vec![case::Region { x: [0.05, 0.15], y: [0.0, a[2].parse().unwrap()], held: false }];
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mut sol = CpuSolver::new(s.params, s.state);
    for i in 0..sol.state.len() { if sol.state.kind[i] == KIND_SOIL { sol.state.vel[i].x = 1.0; } }
    let mut next = 0.0;
    while sol.time < 0.4 {
        sol.step(1e9).unwrap();
        if sol.time >= next { next += 0.02;
            let st = &sol.state; let (mut u, mut n, mut sxy, mut pp) = (0.0, 0, 0.0, 0.0);
            for i in 0..st.len() { if st.kind[i] == KIND_SOIL { u += st.vel[i].x; n += 1; if st.pos[i].y < 0.005 { sxy += st.stress[i][2]; pp += st.pressure[i]; } } }
            println!("t={:.3} u_mean={:.4} bottom sxy_sum={:.1} p_sum={:.1}", sol.time, u / n as f32, sxy, pp);
        }
    }
}
