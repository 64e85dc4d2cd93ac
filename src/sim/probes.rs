//! Where the diagnostics look: the level probes and the heave prisms beside the pile, and
//! one series.csv row of a state (counts, energies, levels, uplift, soil under the pile).

use crate::case::{geometry, CaseFile};
use crate::output::SeriesRow;
use crate::physics::{is_soil_phase, Params, KIND_SEDIMENT, KIND_SOIL, KIND_WATER};
use crate::state::State;

/// Where the diagnostics look: level probes and the heave prism behind the pile.
pub struct Probes {
    pub levels: Option<[f64; 2]>,
    /// The D/2-wide, D-deep prism downstream of the pile (x0, x1, y0, y1): soil particles
    /// that started in it are tracked by their initial position (particles may be reordered).
    pub prism: Option<[f64; 4]>,
    /// Its mirror image upstream of the pile (x0, x1, y0, y1), where the ground settles as
    /// sand is carried under the pile.
    pub prism_up: Option<[f64; 4]>,
    pub dx: f64,
    pub mass_w: f64,
    pub mass_s: f64,
}

impl Probes {
    pub fn new(case: &CaseFile, p: &Params) -> Probes {
        let levels = case.diagnostics.level_probes.or_else(|| {
            let pile = case.sheet_pile.as_ref()?;
            Some([
                0.5 * (pile.x - 0.5 * pile.thickness),
                0.5 * (pile.x + 0.5 * pile.thickness + case.tank.width),
            ])
        });
        // The D/2 x D prisms beside the pile as simulated (its faces and embedment).
        let prisms = geometry::simulated_pile(case).map(|sp| {
            let (x0, x1) = (sp.x - 0.5 * sp.thickness, sp.x + 0.5 * sp.thickness);
            let (d, surface) = (sp.embedment, sp.surface);
            (
                [x1, x1 + 0.5 * d, surface - d, surface],
                [x0 - 0.5 * d, x0, surface - d, surface],
            )
        });
        Probes {
            levels,
            prism: prisms.map(|p| p.0),
            prism_up: prisms.map(|p| p.1),
            dx: case.resolution.dx,
            mass_w: p.mass_w as f64,
            mass_s: p.mass_s as f64,
        }
    }

    /// The pile's faces (upstream x, downstream x), where the two prisms meet it: soil that
    /// started at or upstream of the first and lies downstream of the second has passed
    /// under the tip.
    pub fn pile_faces(&self) -> Option<[f64; 2]> {
        Some([self.prism_up?[1], self.prism?[0]])
    }

    /// Free-surface height at x: the highest water particle within dx of x, plus dx/2.
    fn level(&self, st: &State, x: f64) -> f64 {
        (0..st.len())
            .filter(|&i| st.kind[i] == KIND_WATER && ((st.pos[i].x as f64) - x).abs() < self.dx)
            .map(|i| st.pos[i].y as f64 + 0.5 * self.dx)
            .reduce(f64::max)
            .unwrap_or(f64::NAN)
    }

    pub fn row(&self, st: &State, t: f64, dt: f64, step: u64) -> SeriesRow {
        let mut r = SeriesRow {
            t,
            dt,
            step,
            level_up: f64::NAN,
            level_down: f64::NAN,
            head_difference: f64::NAN,
            uplift: f64::NAN,
            uplift_rate: f64::NAN,
            uplift_upstream: f64::NAN,
            mass_under_pile: f64::NAN,
            ..Default::default()
        };
        for i in 0..st.len() {
            let v2 = st.vel[i].length_squared() as f64;
            match st.kind[i] {
                KIND_WATER => {
                    r.n_water += 1;
                    r.ke_water += 0.5 * self.mass_w * v2;
                    r.vmax_water = r.vmax_water.max(v2.sqrt());
                }
                KIND_SOIL | KIND_SEDIMENT => {
                    r.n_soil += 1;
                    r.ke_soil += 0.5 * self.mass_s * v2;
                    r.vmax_soil = r.vmax_soil.max(v2.sqrt());
                    if st.kind[i] == KIND_SEDIMENT {
                        r.mass_sediment += self.mass_s;
                    }
                }
                _ => {}
            }
        }
        r.mass_water = r.n_water as f64 * self.mass_w;
        r.mass_soil = r.n_soil as f64 * self.mass_s;
        if let Some([a, b]) = self.levels {
            r.level_up = self.level(st, a);
            r.level_down = self.level(st, b);
            r.head_difference = r.level_up - r.level_down;
        }
        if let Some(prism) = self.prism {
            if let Some((u, v)) = prism_motion(st, prism, self.dx) {
                r.uplift = u;
                r.uplift_rate = v;
            }
        }
        if let Some(prism) = self.prism_up {
            if let Some((u, _)) = prism_motion(st, prism, self.dx) {
                r.uplift_upstream = u;
            }
        }
        if let Some([up, down]) = self.pile_faces() {
            // The pile as simulated has its faces on site edges, but a case built otherwise
            // (a VTU read back, a hand-made state) may have a column on the upstream face:
            // it counts as upstream, whichever way f32 rounds it.
            let up = up + FACE_TOLERANCE;
            let n = (0..st.len())
                .filter(|&i| {
                    is_soil_phase(st.kind[i])
                        && (st.pos0[i].x as f64) <= up
                        && (st.pos[i].x as f64) > down
                })
                .count();
            r.mass_under_pile = n as f64 * self.mass_s;
        }
        r
    }
}

/// Initial positions within this of the pile's upstream face [m] count as on it (f32
/// positions of metre-scale tanks resolve about 3e-8 m).
const FACE_TOLERANCE: f64 = 1e-6;

/// Mean vertical displacement and mean vertical speed of the soil-phase particles that
/// started in the rectangle (x0, x1, y0, y1) (tracked by initial position, since particles
/// may be reordered); None when none did. A site whose centre lies on an edge (within
/// dx/1000: the D/2-wide prism ends on a site centre when D/2 is an odd number of dx/2) is
/// out, so that f32 rounding of the positions does not decide it.
fn prism_motion(st: &State, [x0, x1, y0, y1]: [f64; 4], dx: f64) -> Option<(f64, f64)> {
    let e = 1e-3 * dx;
    let (mut sum, mut vsum, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..st.len() {
        let o = st.pos0[i];
        let (ox, oy) = (o.x as f64, o.y as f64);
        let inside = ox > x0 + e && ox < x1 - e && oy > y0 + e && oy < y1 - e;
        if is_soil_phase(st.kind[i]) && inside {
            sum += (st.pos[i].y - o.y) as f64;
            vsum += st.vel[i].y as f64;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64, vsum / n as f64))
}
