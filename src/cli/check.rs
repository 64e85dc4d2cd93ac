//! `seepsph check CASE`: the case validated, its derived constants, time step, particle
//! counts, inflow, outflow and erosion settings printed; nothing is run or written.

use super::args::CheckArgs;
use seepsph::case::Derived;
use seepsph::case::{self, CaseFile, Overrides};
use seepsph::physics::KIND_NAMES;
use seepsph::sim;
use std::path::Path;
use std::process::ExitCode;

pub fn check(args: &CheckArgs) -> ExitCode {
    match load_case(args) {
        Ok(c) => {
            print_check(&c, &args.case);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The case of `check`, with the command line's overrides, validated.
fn load_case(args: &CheckArgs) -> Result<CaseFile, case::CaseError> {
    let text = case::read_with_sets(&args.case, &args.over.set)?;
    let o = Overrides {
        t_end: args.over.t_end,
        dx: args.over.dx,
        frame_every: None,
        rise_rate: args.over.rise_rate,
    };
    case::parse_validated(&text, &args.case.display().to_string(), &o)
}

/// The classical answers for a case's own sheet pile (`seepage::pile_answer`).
fn print_pile(c: &CaseFile) {
    match seepsph::seepage::pile_answer(c) {
        None => {}
        Some(Err(e)) => println!("sheet pile      no seepage solution: {e}"),
        Some(Ok(a)) => {
            println!(
                "sheet pile      as simulated: embedment D = {} m, thickness {} m ({} particle column{}), centre x = {} m (as stated: D = {} m, thickness {} m)",
                a.simulated_embedment_m,
                a.simulated_thickness_m,
                a.simulated_columns,
                if a.simulated_columns == 1 { "" } else { "s" },
                a.simulated_x_m,
                a.embedment_m,
                a.thickness_m
            );
            println!(
                "                Terzaghi's D/2 x D prism heaves (FS = 1) at dh_c = {:.4} m (mean excess head on its base {:.3} dh; {:.4} m for the pile as stated)",
                a.terzaghi_head_m, a.prism_head_ratio, a.terzaghi_head_stated_m
            );
            println!(
                "                exit gradient next to the pile (top D/10) {:.3} per m of dh: it reaches i_c = {:.4} at dh = {:.4} m",
                a.exit_gradient_per_m, a.critical_gradient, a.exit_gradient_head_m
            );
        }
    }
}

/// The report of `check`.
fn print_check(c: &CaseFile, path: &Path) {
    let setup = sim::setup(c);
    let d: &Derived = &setup.derived;
    println!("case            {} ({})", c.name, path.display());
    if !c.description.is_empty() {
        println!("                {}", c.description);
    }
    println!(
        "resolution      dx = {} m, h = {:.5} m (h/dx = {}), support 2h = {:.5} m, {} wall layers",
        c.resolution.dx, d.h, c.resolution.h_over_dx, d.support, c.resolution.boundary_layers
    );
    if let Some(w) = &c.water {
        // renormalised_in_soil is the hydrostatic form where no water sees soil (sim::setup).
        let hydrostatic = setup.params.delta_form == seepsph::physics::DELTA_HYDROSTATIC;
        let form = if w.delta_form == "renormalised_in_soil" && hydrostatic {
            "hydrostatic: no soil".to_string()
        } else {
            w.delta_form.clone()
        };
        println!(
            "water           c0 = {:.3} m/s, Tait B = {:.4e} Pa, delta-SPH {} ({form})",
            d.c_water, d.tait_b, w.delta
        );
    }
    if let Some(s) = &c.soil {
        println!(
            "soil            E used = {:.4e} Pa (stiffness_scale {}), G = {:.4e} Pa, K = {:.4e} Pa ({})",
            d.young_modulus_used, d.stiffness_scale, d.shear_modulus, d.bulk_modulus, d.bulk_modulus_rule
        );
        println!(
            "                c_soil = {:.3} m/s, grain density = {:.1} kg/m^3, porosity {} (follows the skeleton), k = {} m/s ({}), tank walls {}",
            d.c_soil, d.grain_density, s.porosity, s.permeability, s.permeability_law, s.walls
        );
        if c.water.is_some() {
            println!(
                "                coupling {}: submerged unit weight = {:.1} N/m^3, critical gradient i_c = {:.4}",
                d.coupling, d.submerged_unit_weight, d.critical_gradient
            );
        }
    }
    // The implicit drag's time scale is shown but limits no step.
    let drag = if c.run.drag == "implicit" {
        format!("drag {:.4e} implicit, not limiting", d.dt_drag)
    } else {
        format!("drag {:.4e}", d.dt_drag)
    };
    println!(
        "time step       dt0 = {:.4e} s (CFL {:.4e}, viscous {:.4e}, {drag})",
        d.dt_initial, d.dt_cfl, d.dt_viscous
    );
    let est = (c.run.t_end / d.dt_initial).ceil();
    let evals = seepsph::solver::force_evaluations(&setup.params);
    println!(
        "run             t_end = {} s: about {est:.0} steps at dt0, {} ({evals} force \
         evaluation{} per step)",
        c.run.t_end,
        c.run.integrator,
        if evals == 1 { "" } else { "s" }
    );
    let counts = setup.state.counts();
    let list: Vec<String> = KIND_NAMES
        .iter()
        .zip(counts)
        .map(|(n, k)| format!("{n} {k}"))
        .collect();
    println!(
        "particles       {}, idle {} (total {})",
        list.join(", "),
        setup.state.idle(),
        setup.state.len()
    );
    if let Some(f) = c.inflow_spec() {
        println!(
            "inflow          {} columns from x = {} m, level {} m rising {} m/s ({:.0}x the experiment's 2 cm/min) up to {} m, {} spare particles",
            f.cols,
            f.x0,
            f.level,
            f.rise_rate,
            f.rise_rate / seepsph::sim::EXPERIMENT_RISE_RATE,
            f.max_level,
            f.capacity
        );
    }
    if let Some(o) = &c.outflow {
        println!(
            "outflow         water entering x = [{}, {}], y = [{}, {}] m is removed",
            o.x[0], o.x[1], o.y[0], o.y[1]
        );
    }
    if let Some(e) = &c.erosion {
        println!(
            "erosion         a free grain (P < {1:.4e} Pa) detaches at an upward local gradient >= {0:.4}; sediment back at P >= {1:.4e} Pa is deposited",
            e.critical_gradient.unwrap_or(d.critical_gradient),
            e.contact_pressure
                .unwrap_or(d.submerged_unit_weight * c.resolution.dx)
        );
    }
    print_pile(c);
    for w in c.warnings() {
        println!("warning         {w}");
    }
}
