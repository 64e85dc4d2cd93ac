// Shared by every pass: prepended (by src/gpu/shader.rs) to each pass file before compilation.
// The Params struct mirrors src/physics/mod.rs field for field (scalars only, 4-byte aligned,
// so no implicit padding); tests/gpu_layout.rs checks size and offsets against the Rust struct.
// Function names follow src/physics (mod.rs) and src/cpu; the kernel is in kernel.wgsl.

struct Params {
    h: f32,
    support: f32,
    alpha_d: f32,
    dx: f32,
    grid_x0: f32,
    grid_y0: f32,
    cell_height: f32,
    cell_width: f32,
    grid_nx: u32,
    grid_ny: u32,
    n_particles: u32,
    gravity: f32,
    cfl: f32,
    rho0_w: f32,
    tait_b: f32,
    tait_gamma: f32,
    c_w: f32,
    mu_w: f32,
    alpha_w: f32,
    beta_w: f32,
    mass_w: f32,
    delta_w: f32,
    rho0_s: f32,
    bulk_k: f32,
    shear_g: f32,
    c_s: f32,
    mc_alpha3: f32,
    mc_kc: f32,
    p_apex: f32,
    rho_apex_s: f32,
    alpha_s: f32,
    beta_s: f32,
    mass_s: f32,
    soil_weight: f32,
    drag_w: f32,
    drag_s: f32,
    buoyancy_fraction: f32,
    porosity: f32,
    coupling: u32,
    permeability_law: u32,
    kc_scale: f32,
    tank_w: f32,
    tank_h: f32,
    inflow_x0: f32,
    inflow_level0: f32,
    inflow_rate: f32,
    inflow_max: f32,
    inflow_cols: u32,
    outflow_x0: f32,
    outflow_x1: f32,
    outflow_y0: f32,
    outflow_y1: f32,
    erosion_gradient: f32,
    rho_contact_s: f32,
    // Steps between soil filters (filter.wgsl, a linear MLS fit of density and stress), 0 = off.
    filter_every: u32,
    load_acc: f32,
    load_y0: f32,
    load_x0: f32,
    load_x1: f32,
    soil_walls: u32,
    // Host only (solver::schedule): 0 predictor-corrector, 1 leapfrog.
    integrator: u32,
    // DRAG_EXPLICIT (in momentum) or DRAG_IMPLICIT (drag.wgsl; physics::drag).
    drag: u32,
    // 0 plain, 1 corrected (physics::kernel::gradient_correction).
    soil_gradient: u32,
    // 0 hydrostatic, 1 renormalised (density_gradient.wgsl; cpu::density::delta_diffusion).
    delta_form: u32,
    // 1: no porous particle, the hosts skip pore_transport.wgsl (physics::Params::no_porous).
    no_porous: u32,
}

// Params::drag (physics::drag): with the implicit drag the momentum pass leaves the drag
// to drag.wgsl.
const DRAG_EXPLICIT: u32 = 0u;
const DRAG_IMPLICIT: u32 = 1u;

// x bit for bit, as a value the shader compiler cannot see through. Mesa's llvmpipe (lavapipe
// and GL) reorders floating-point sums, (a + b) + c -> (a + c) + b, and factors a*b + a*c into
// a*(b + c), on operations not marked exact (naga marks none); that rounds differently from
// the CPU, and would fold a compensated sum's residual y - ((x + y) - x) to 0. A partial sum
// passed through `fence` is added as written. n_particles < 2^31, so the OR sets no bit, but
// the compiler cannot know it.
fn fence(x: f32, p: Params) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) | (p.n_particles >> 31u));
}

fn fence2(x: vec2<f32>, p: Params) -> vec2<f32> {
    return bitcast<vec2<f32>>(bitcast<vec2<u32>>(x) | vec2<u32>(p.n_particles >> 31u));
}

// Particle kinds (src/physics/mod.rs).
const KIND_WATER: u32 = 0u;
const KIND_SOIL: u32 = 1u;
const KIND_WALL: u32 = 2u;
const KIND_PILE: u32 = 3u;
const KIND_GRID: u32 = 4u;
// A spare or removed slot (cpu::inflow): in no grid cell, never moves.
const KIND_IDLE: u32 = 5u;
// Eroded soil (physics::KIND_SEDIMENT): soil with no shear stress, carried by the water.
const KIND_SEDIMENT: u32 = 6u;

// The grid (solver::grid): cell_of of an idle particle, the rows a gather visits above and
// below its own, the cells per kernel support along x.
const NO_CELL: u32 = 0xffffffffu;
const CELL_REACH: i32 = 1;
const CELL_SPLIT: i32 = 3;

// Walls and pile: fixed, impermeable, seen by both phases.
fn is_boundary(kind: u32) -> bool {
    return kind == KIND_WALL || kind == KIND_PILE;
}

// What the soil sees as a wall: boundaries and held soil.
fn is_soil_wall(kind: u32) -> bool {
    return kind >= KIND_WALL && kind <= KIND_GRID;
}

// The soil phase that moves: the skeleton and its eroded grains.
fn is_soil_phase(kind: u32) -> bool {
    return kind == KIND_SOIL || kind == KIND_SEDIMENT;
}

// Particles that are integrated in time: water and the moving soil phase.
fn is_mobile(kind: u32) -> bool {
    return kind == KIND_WATER || is_soil_phase(kind);
}

// What the water sees as porous soil (drag): free, eroded and held soil.
fn is_porous(kind: u32) -> bool {
    return is_soil_phase(kind) || kind == KIND_GRID;
}

// Tait equation of state (16): P = B ((rho/rho0)^lambda - 1).
fn tait_pressure(rho: f32, p: Params) -> f32 {
    return p.tait_b * (pow(rho / p.rho0_w, p.tait_gamma) - 1.0);
}

// Hooke pressure of the soil skeleton (19) with the tension cut-off at the apex.
fn hooke_pressure(rho: f32, p: Params) -> f32 {
    return max(p.bulk_k * (rho / p.rho0_s - 1.0), p.p_apex);
}

// The erosion law (physics::erosion_step): a free skeleton grain (density below the contact
// density rho_contact_s) under an upward local gradient of at least erosion_gradient becomes
// sediment; sediment back in contact with the gradient below critical rejoins the skeleton.
fn erosion_step(kind: u32, rho: f32, i_up: f32, p: Params) -> u32 {
    if p.erosion_gradient <= 0.0 {
        return kind;
    }
    let lifted = i_up >= p.erosion_gradient;
    let free = rho < p.rho_contact_s;
    if kind == KIND_SOIL && lifted && free {
        return KIND_SEDIMENT;
    }
    if kind == KIND_SEDIMENT && !lifted && !free {
        return KIND_SOIL;
    }
    return kind;
}

// sqrt(J2) of a plane-strain deviatoric stress (sxx, syy, sxy, szz).
fn sqrt_j2(s: vec4<f32>) -> f32 {
    return sqrt(0.5 * (s.x * s.x + s.y * s.y + s.w * s.w) + s.z * s.z);
}

// Mohr-Coulomb return (Drucker-Prager plane-strain match): scale the deviatoric stress back
// onto the cap k_c + 3 alpha P when it lies outside; no shear at or below the apex.
fn mohr_coulomb_return(s: vec4<f32>, pressure: f32, p: Params) -> vec4<f32> {
    let cap = max(p.mc_kc + p.mc_alpha3 * pressure, 0.0);
    let j = sqrt_j2(s);
    if j > cap {
        var r = 0.0;
        if j > 0.0 {
            r = cap / j;
        }
        return s * r;
    }
    return s;
}

// floor(a / b) as Rust computes `(a / b).floor() as i32` in f32: the quotient correctly
// rounded (round to nearest, ties to even), then floored. WGSL allows f32 division to be
// off by 2.5 ulp, which would move particles that sit on a cell edge into the neighbouring
// cell; this does the division exactly on the integer significands, so the cell index equals
// the CPU's bit for bit on every adapter. b must be positive, normal and >= 2^-100 (the
// cell size).
// NaN gives 0 and +inf gives i32 max, like Rust's saturating cast; the result saturates.
fn div_floor_rn(a: f32, b: f32) -> i32 {
    let ab = bitcast<u32>(a);
    let mag = ab & 0x7fffffffu;
    if mag > 0x7f800000u {
        return 0; // NaN
    }
    let negative = (ab >> 31u) != 0u;
    let ea = i32(mag >> 23u);
    let bb = bitcast<u32>(b);
    let eb = i32((bb >> 23u) & 0xffu);
    let mb = (bb & 0x7fffffu) | 0x800000u;
    if ea == 0 {
        // Zero or subnormal a = m 2^-149: |a / b| < 1 for b >= 1. A negative quotient floors
        // to -1 unless it rounds to -0, i.e. unless |a| / b <= 2^-150 (the tie goes to 0):
        // m 2^(151 - eb) > mb, with b = mb 2^(eb - 150).
        if !negative || mag == 0u {
            return 0;
        }
        let s = 151 - eb;
        if s >= 24 || (s > 0 && mag > (mb >> u32(s))) {
            return -1;
        }
        return 0;
    }
    if ea == 255 {
        if negative {
            return -2147483647 - 1;
        }
        return 2147483647;
    }
    var ma = (mag & 0x7fffffu) | 0x800000u;
    // |a| / b = (ma / mb) 2^e; bring ma / mb into [1, 2).
    var e = ea - eb;
    var r = ma;
    if r < mb {
        r = r << 1u;
        e = e - 1;
    }
    // Long division: 24 significant bits of the quotient and the remainder.
    var q = 1u;
    r = r - mb;
    for (var k = 0; k < 23; k = k + 1) {
        r = r << 1u;
        q = q << 1u;
        if r >= mb {
            r = r - mb;
            q = q | 1u;
        }
    }
    // Round to nearest, ties to even.
    let r2 = r << 1u;
    if r2 > mb || (r2 == mb && (q & 1u) == 1u) {
        q = q + 1u;
        if q == 0x1000000u {
            q = 0x800000u;
            e = e + 1;
        }
    }
    // |a / b| rounded = q 2^(e - 23); floor of the signed value.
    let sh = e - 23;
    var ip: u32; // integer part of the magnitude
    var frac = false; // magnitude has a fractional part
    if sh >= 0 {
        if sh >= 8 {
            // q 2^sh >= 2^31: saturate.
            if negative {
                return -2147483647 - 1;
            }
            return 2147483647;
        }
        ip = q << u32(sh);
    } else if sh <= -25 {
        ip = 0u;
        frac = true;
    } else {
        let s = u32(-sh);
        ip = q >> s;
        frac = (q & ((1u << s) - 1u)) != 0u;
    }
    if negative {
        if frac {
            return -i32(ip) - 1;
        }
        return -i32(ip);
    }
    return i32(ip);
}

// Cell coordinates of a position, clamped into the grid (cpu::grid::cell_coords).
fn cell_coords(x: vec2<f32>, p: Params) -> vec2<i32> {
    let cx = div_floor_rn(x.x - p.grid_x0, p.cell_width);
    let cy = div_floor_rn(x.y - p.grid_y0, p.cell_height);
    return vec2<i32>(clamp(cx, 0, i32(p.grid_nx) - 1), clamp(cy, 0, i32(p.grid_ny) - 1));
}

// Rows of cells a gather visits around cell `cc`, first and last (cpu::grid::neighbour_rows).
fn neighbour_rows(cc: vec2<i32>, p: Params) -> vec2<i32> {
    return vec2<i32>(max(cc.y - CELL_REACH, 0), min(cc.y + CELL_REACH, i32(p.grid_ny) - 1));
}

// The cells of row `yy` around `cc`: the first and one past the last (cpu::grid::row_cells).
// They are contiguous, so their particles are sorted[start[first] .. start[past_last]].
fn row_cells(cc: vec2<i32>, yy: i32, p: Params) -> vec2<u32> {
    let nx = i32(p.grid_nx);
    let row = yy * nx;
    return vec2<u32>(
        u32(row + max(cc.x - CELL_SPLIT, 0)),
        u32(row + min(cc.x + CELL_SPLIT, nx - 1)) + 1u,
    );
}

// Linear index of the workgroup in a dispatch folded into y (more than 65535 workgroups).
// A candidate record's position (gpu::grid::GpuGrid::cand): the bits of pos[j].
fn cand_pos(c: vec4<u32>) -> vec2<f32> {
    return vec2<f32>(bitcast<f32>(c.x), bitcast<f32>(c.y));
}

fn folded_workgroup(wid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wid.x + wid.y * nwg.x;
}

// ---- Simulated time (src/gpu/timestep.rs: `Clock`, the #[repr(C)] mirror) ----
// One storage buffer per run, owned by the GPU between host writes: `time_step`
// (shaders/timestep.wgsl) picks each step's dt and advances t; integrate reads dt. Time is a
// double-single pair t = t_hi + t_lo (|t_lo| <= ulp(t_hi) / 2), about 48 significant bits.
// The host writes target_* (where to land), dt_const and c_max; it reads t and the dt
// statistics back. Scalars only (no implicit padding), 64 bytes; checked by
// tests/gpu_layout.rs.
struct Clock {
    t_hi: f32,
    t_lo: f32,
    target_hi: f32,
    target_lo: f32,
    // This step's dt; 0 once t >= target (integrate then leaves the state unchanged).
    dt: f32,
    dt_min: f32,
    dt_max: f32,
    // Steps taken with dt > 0.
    steps: u32,
    // Constant (viscous, drag) limit, cpu::timestep::constant_limit; f32::MAX for none.
    dt_const: f32,
    // Phase-dependent sound speed of cpu::timestep::time_step.
    c_max: f32,
    // Always 0 (the host never writes anything else): the run-time zero of `ds_keep`.
    zero: u32,
    // dt of the last step that moved (dt > 0), for the series output.
    dt_last: f32,
    // Set to 1 by time_step when a speed or acceleration is not finite: the clock stops
    // (dt = 0 from then on, the state stays as it blew up) and the host reports it.
    fault: u32,
    // Smallest dt of the steps shortened to land on the target (dt_min excludes them).
    dt_min_landing: f32,
    _pad1: u32,
    _pad2: u32,
}

// The double-single arithmetic below is exact only if the compiler evaluates it as written:
// (a + b) - a = b holds in real arithmetic, and Mesa (lavapipe, llvmpipe) does fold it,
// which zeroes every error term (WGSL has no `precise`). `ds_keep` ORs a zero the compiler
// cannot see (read from a buffer at run time: Clock.zero) into the bits of each
// intermediate, so no algebraic identity applies across it. It costs one OR.
fn ds_keep(x: f32, zero: u32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) | zero);
}

// Error-free sum (Knuth's two-sum): a + b = s + e exactly, s = fl(a + b). `zero` must be a
// run-time 0.
fn two_sum(a: f32, b: f32, zero: u32) -> vec2<f32> {
    let s = ds_keep(a + b, zero);
    let bb = ds_keep(s - a, zero);
    let e = (a - ds_keep(s - bb, zero)) + (b - bb);
    return vec2<f32>(s, e);
}

// Error-free sum for |a| >= |b| (or a = 0): the renormalisation of a double-single.
fn quick_two_sum(a: f32, b: f32, zero: u32) -> vec2<f32> {
    let s = ds_keep(a + b, zero);
    let e = b - ds_keep(s - a, zero);
    return vec2<f32>(s, e);
}

// Double-single t = (hi, lo) + f32 b, renormalised.
fn ds_add_f32(t: vec2<f32>, b: f32, zero: u32) -> vec2<f32> {
    let s = two_sum(t.x, b, zero);
    return quick_two_sum(s.x, s.y + t.y, zero);
}

// (a - b) rounded to f32, for double-singles a and b.
fn ds_sub_to_f32(a: vec2<f32>, b: vec2<f32>, zero: u32) -> f32 {
    let d = two_sum(a.x, -b.x, zero);
    return d.x + (d.y + (a.y - b.y));
}

// Will the next time_step advance the clock? (Its own test: no fault and target - t > 0.)
// Passes that change the state outside the integration (inflow.wgsl) act only then, so the
// dt = 0 steps that end a batch change nothing, as on the CPU, which takes no such steps.
fn clock_running(c: Clock) -> bool {
    let t = vec2<f32>(c.t_hi, c.t_lo);
    let tgt = vec2<f32>(c.target_hi, c.target_lo);
    // Written as time_step tests it (`remaining <= 0` stops), so that an unbounded target
    // (whose remaining time is not a finite number) runs alike in both.
    return c.fault == 0u && !(ds_sub_to_f32(tgt, t, c.zero) <= 0.0);
}

