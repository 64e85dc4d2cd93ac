//! Every composed shader parses and validates with naga, and each WGSL struct shared with
//! Rust has the Rust `#[repr(C)]` struct's size and member offsets, read from naga's
//! layouter on the parsed module. No GPU needed.

use seepsph::gpu::scan::ScanLevel;
use seepsph::gpu::shader;
use seepsph::gpu::timestep::Clock;
use seepsph::physics::Params;
use seepsph::solver::InflowState;
use std::mem::{offset_of, size_of};

fn parse(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: WGSL parse error:\n{}", e.emit_to_string(src)));
    let mut v = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
    v.validate(&module)
        .unwrap_or_else(|e| panic!("{name}: naga validation error:\n{}", e.emit_to_string(src)));
    module
}

/// (size, [(member name, offset)]) of the struct `name` in `module`.
fn wgsl_struct(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the module"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    assert_eq!(layouter[handle].size, *span);
    let members = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (*span, members)
}

macro_rules! rust_layout {
    ($t:ty; $($f:ident),* $(,)?) => {
        vec![$((stringify!($f).to_string(), offset_of!($t, $f) as u32)),*]
    };
}

fn params_rust() -> Vec<(String, u32)> {
    rust_layout!(Params;
        h, support, alpha_d, dx, grid_x0, grid_y0, cell_height, cell_width, grid_nx, grid_ny, n_particles,
        gravity, cfl, rho0_w, tait_b, tait_gamma, c_w, mu_w, alpha_w, beta_w, mass_w, delta_w,
        rho0_s, bulk_k, shear_g, c_s, mc_alpha3, mc_kc, p_apex, rho_apex_s, alpha_s, beta_s,
        mass_s, soil_weight, drag_w, drag_s, buoyancy_fraction, porosity, coupling,
        permeability_law, kc_scale, tank_w, tank_h,
        inflow_x0, inflow_level0, inflow_rate, inflow_max, inflow_cols, outflow_x0,
        outflow_x1, outflow_y0, outflow_y1, erosion_gradient, rho_contact_s, filter_every,
        load_acc, load_y0, load_x0, load_x1, soil_walls, integrator, drag, soil_gradient,
        delta_form, no_porous)
}

fn check_struct(
    module: &naga::Module,
    file: &str,
    name: &str,
    size: usize,
    rust: &[(String, u32)],
) {
    let (wsize, wmembers) = wgsl_struct(module, name);
    // The Rust list must cover the whole struct: every member is 4 bytes, no padding.
    assert_eq!(
        rust.len() * 4,
        size,
        "{name}: the Rust field list in this test misses fields"
    );
    assert_eq!(
        wsize as usize, size,
        "{file}: WGSL {name} size {wsize} != Rust {size}"
    );
    assert_eq!(
        wmembers.len(),
        rust.len(),
        "{file}: WGSL {name} has {} members, Rust {}",
        wmembers.len(),
        rust.len()
    );
    for (w, r) in wmembers.iter().zip(rust) {
        assert_eq!(
            w, r,
            "{file}: {name} member (name, offset) WGSL {w:?} != Rust {r:?}"
        );
    }
}

#[test]
fn every_composed_shader_validates() {
    let all = shader::all_composed();
    assert!(all.len() >= 4);
    assert!(all.iter().any(|(n, _)| *n == "momentum.wgsl"));
    for (name, src) in &all {
        parse(name, src);
    }
    // Other workgroup sizes compose too (the passes take the size from Rust).
    for wg in [32, 64, 256] {
        parse("scan.wgsl", &shader::compose(shader::SCAN, wg));
        parse("hash_count.wgsl", &shader::compose(shader::HASH_COUNT, wg));
    }
}

/// The device asks for `STORAGE_BUFFERS_NEEDED` storage buffers per shader stage
/// (`gpu::context::required_limits`) and refuses an adapter with fewer: no entry point may
/// bind more (its pipeline would fail on an adapter at that limit), and the widest binds
/// exactly that many (so no adapter is refused for buffers no pass binds).
#[test]
fn the_widest_pass_binds_the_storage_buffers_the_device_asks_for() {
    use seepsph::gpu::context::STORAGE_BUFFERS_NEEDED;
    let mut widest = (0, String::new());
    for (name, src) in shader::all_composed() {
        let module = parse(name, &src);
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap();
        for (k, ep) in module.entry_points.iter().enumerate() {
            let uses = info.get_entry_point(k);
            let n = module
                .global_variables
                .iter()
                .filter(|(h, g)| {
                    matches!(g.space, naga::AddressSpace::Storage { .. }) && !uses[*h].is_empty()
                })
                .count() as u32;
            assert!(
                n <= STORAGE_BUFFERS_NEEDED,
                "{name} {}: {n} storage buffers, the device asks for {STORAGE_BUFFERS_NEEDED}",
                ep.name
            );
            if n > widest.0 {
                widest = (n, format!("{name} {}", ep.name));
            }
        }
    }
    assert_eq!(
        widest.0, STORAGE_BUFFERS_NEEDED,
        "the widest pass: {}",
        widest.1
    );
}

#[test]
fn params_layout_matches_rust() {
    let rust = params_rust();
    // Params is in common.wgsl, so in every composed shader: check them all.
    for (name, src) in shader::all_composed() {
        let m = parse(name, &src);
        check_struct(&m, name, "Params", size_of::<Params>(), &rust);
    }
}

#[test]
fn scan_level_layout_matches_rust() {
    let src = shader::compose(shader::SCAN, shader::WG_SCAN);
    let m = parse("scan.wgsl", &src);
    let rust = rust_layout!(ScanLevel; n_src, n, n_blocks, _pad);
    check_struct(&m, "scan.wgsl", "ScanLevel", size_of::<ScanLevel>(), &rust);
}

#[test]
fn common_has_the_shared_functions() {
    let m = parse("common.wgsl", &shader::compose("", 64));
    let names: Vec<&str> = m
        .functions
        .iter()
        .filter_map(|(_, f)| f.name.as_deref())
        .collect();
    for f in [
        "wendland_w",
        "wendland_grad_factor",
        "is_boundary",
        "is_soil_wall",
        "is_porous",
        "tait_pressure",
        "hooke_pressure",
        "sqrt_j2",
        "mohr_coulomb_return",
        "cell_coords",
    ] {
        assert!(names.contains(&f), "common.wgsl lacks fn {f}");
    }
}

/// The value of the WGSL constant `name` in `module` (an i32 or u32 literal).
fn wgsl_const(module: &naga::Module, name: &str) -> i64 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("const {name} not in common.wgsl"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::I32(v)) => v as i64,
        naga::Expression::Literal(naga::Literal::U32(v)) => v as i64,
        ref e => panic!("const {name}: not an i32 or u32 literal: {e:?}"),
    }
}

#[test]
fn common_constants_match_rust() {
    // The grid's shape and the particle kinds, which both twins branch on: a grid constant
    // changed on one side only would scan other cells than the other side.
    use seepsph::physics::*;
    use seepsph::solver::grid::{CELL_REACH, CELL_SPLIT, NO_CELL};
    let m = parse("common.wgsl", &shader::compose("", 64));
    for (name, rust) in [
        ("CELL_REACH", CELL_REACH as i64),
        ("CELL_SPLIT", CELL_SPLIT as i64),
        ("NO_CELL", NO_CELL as i64),
        ("KIND_WATER", KIND_WATER as i64),
        ("KIND_SOIL", KIND_SOIL as i64),
        ("KIND_WALL", KIND_WALL as i64),
        ("KIND_PILE", KIND_PILE as i64),
        ("KIND_GRID", KIND_GRID as i64),
        ("KIND_IDLE", KIND_IDLE as i64),
        ("KIND_SEDIMENT", KIND_SEDIMENT as i64),
    ] {
        assert_eq!(wgsl_const(&m, name), rust, "common.wgsl {name}");
    }
    // And the check sees a change.
    let src = shader::compose("", 64).replacen(
        "const CELL_SPLIT: i32 = 3;",
        "const CELL_SPLIT: i32 = 2;",
        1,
    );
    assert_ne!(
        wgsl_const(&parse("changed", &src), "CELL_SPLIT"),
        CELL_SPLIT as i64
    );
}

#[test]
fn layout_check_catches_a_mismatch() {
    // Swap two members of the WGSL Params: same size, wrong offsets. The check must fail.
    let src = shader::compose("", 64).replacen(
        "    h: f32,\n    support: f32,",
        "    support: f32,\n    h: f32,",
        1,
    );
    assert_ne!(
        src,
        shader::compose("", 64),
        "the test's replacement did not apply"
    );
    let m = parse("mutated", &src);
    let rust = params_rust();
    let r = std::panic::catch_unwind(|| {
        check_struct(&m, "mutated", "Params", size_of::<Params>(), &rust)
    });
    assert!(r.is_err(), "swapped members were not detected");
}

#[test]
fn clock_layout_matches_rust() {
    let rust = rust_layout!(Clock;
        t_hi, t_lo, target_hi, target_lo, dt, dt_min, dt_max, steps, dt_const, c_max, zero,
        dt_last, fault, dt_min_landing, _pad1, _pad2);
    assert_eq!(
        size_of::<Clock>() % 16,
        0,
        "Clock must be a 16-byte multiple (uniform)"
    );
    // Clock is in common.wgsl: check every composed shader, the two that bind it included.
    let all = shader::all_composed();
    for want in ["timestep.wgsl", "integrate.wgsl", "stress.wgsl"] {
        assert!(all.iter().any(|(n, _)| *n == want), "{want} not composed");
    }
    for (name, src) in all {
        let m = parse(name, &src);
        check_struct(&m, name, "Clock", size_of::<Clock>(), &rust);
    }
}

#[test]
fn integrate_stage_uniform_is_16_bytes() {
    let m = parse(
        "integrate.wgsl",
        &shader::compose(shader::INTEGRATE, shader::WG_PARTICLES),
    );
    let (size, members) = wgsl_struct(&m, "Stage");
    assert_eq!(size, 16);
    assert_eq!(members[0], ("stage".to_string(), 0));
}

#[test]
fn inflow_state_layout_matches_rust() {
    let rust = rust_layout!(InflowState;
        top_bits, removed, next_free, spawned, row_first, row_count, row_y_bits, exhausted);
    let src = shader::compose(shader::INFLOW, shader::WG_PARTICLES);
    let m = parse("inflow.wgsl", &src);
    check_struct(
        &m,
        "inflow.wgsl",
        "InflowState",
        size_of::<InflowState>(),
        &rust,
    );
}
