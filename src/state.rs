//! The particle state, structure of arrays, as the GPU will hold it. Backend-agnostic.

use glam::Vec2;

/// Integrated and derived fields of every particle. `rho` is the density of the particle's
/// own phase; boundary particles are dynamic boundaries (paper §6) for the water, so their
/// `rho` is a water density. `pressure` follows from `rho` by the EOS (eqs. 32, 35) after
/// every stage: Tait for water and boundaries, Hooke for soil.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct State {
    pub pos: Vec<Vec2>,
    pub vel: Vec<Vec2>,
    pub rho: Vec<f32>,
    /// Deviatoric stress of soil particles (sxx, syy, sxy, szz), plane strain.
    pub stress: Vec<[f32; 4]>,
    pub pressure: Vec<f32>,
    pub kind: Vec<u32>,
    /// Stable particle number (index at creation); the solver may reorder particles.
    pub id: Vec<u32>,
    /// Initial positions, for displacement and uplift diagnostics.
    pub pos0: Vec<Vec2>,
    /// Transport velocity u: the velocity a particle moves with. For water the mixture's
    /// volume flux u = v_s + n (v - v_s) (the skeleton's velocity plus Darcy's flux, with n
    /// and v_s interpolated at the particle, `cpu::pore_transport`); `vel` is the pore velocity, on
    /// which the drag and the momentum act. Equal to `vel` in free water and for every other
    /// kind.
    pub vel_adv: Vec<Vec2>,
    /// Kinematic density: rho0_s for soil as the case places it (`case::geometry`), then
    /// integrated with the continuity rate of `rho` but neither the tension cap nor the
    /// sediment's no-tension floor, so rho_kin / rho0_s = V0 / V follows the skeleton's
    /// volume also where the soil loosens past the apex; the soil's porosity follows from
    /// it (`physics::skeleton_porosity`). Equal to `rho` for water; not integrated for
    /// walls and held soil.
    pub rho_kin: Vec<f32>,
    /// The rounding residuals of (x, y, rho, rho_kin) that the compensated sums of the
    /// integration carry (Kahan 1965, `solver::compensated_add`): a particle's value is the
    /// f32 field plus its residual, so that increments far below the field's spacing (a
    /// slow consolidation: dt drho below half an ulp of rho = 1000) still accumulate. Zero
    /// at creation and for walls, pile and held soil.
    pub residual: Vec<[f32; 4]>,
}

impl State {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    pub fn push(&mut self, pos: Vec2, kind: u32, rho: f32, stress: [f32; 4]) {
        self.pos.push(pos);
        self.vel.push(Vec2::ZERO);
        self.rho.push(rho);
        self.stress.push(stress);
        self.pressure.push(0.0);
        self.kind.push(kind);
        self.id.push(self.id.len() as u32);
        self.pos0.push(pos);
        self.vel_adv.push(Vec2::ZERO);
        self.rho_kin.push(rho);
        self.residual.push([0.0; 4]);
    }

    /// `clone_from(o)` with the fields copied by two threads, about half the bytes each (a
    /// step copies its start state: one memcpy of every field takes one core's bandwidth).
    /// `o` is taken apart field by field, so a field added to `State` cannot be left out.
    pub fn copy_from(&mut self, o: &State) {
        let State {
            pos,
            vel,
            rho,
            stress,
            pressure,
            kind,
            id,
            pos0,
            vel_adv,
            rho_kin,
            residual,
        } = o;
        rayon::join(
            || {
                self.pos.clone_from(pos);
                self.stress.clone_from(stress);
                self.pos0.clone_from(pos0);
                self.rho.clone_from(rho);
                self.kind.clone_from(kind);
            },
            || {
                self.vel.clone_from(vel);
                self.residual.clone_from(residual);
                self.vel_adv.clone_from(vel_adv);
                self.pressure.clone_from(pressure);
                self.id.clone_from(id);
                self.rho_kin.clone_from(rho_kin);
            },
        );
    }

    /// Reorder every field so that new index k holds old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        reorder(&mut self.pos, order);
        reorder(&mut self.vel, order);
        reorder(&mut self.rho, order);
        reorder(&mut self.stress, order);
        reorder(&mut self.pressure, order);
        reorder(&mut self.kind, order);
        reorder(&mut self.id, order);
        reorder(&mut self.pos0, order);
        reorder(&mut self.vel_adv, order);
        reorder(&mut self.rho_kin, order);
        reorder(&mut self.residual, order);
    }

    /// A copy in creation (id) order, for comparisons and output (the ids need not be
    /// contiguous: a VTU read back lacks the idle slots).
    pub fn by_id(&self) -> State {
        let mut order: Vec<u32> = (0..self.len() as u32).collect();
        order.sort_unstable_by_key(|&k| self.id[k as usize]);
        let mut s = self.clone();
        s.permute(&order);
        s
    }

    /// Particle counts per physical kind, in `KIND_NAMES` order (idle slots not counted:
    /// see `idle`).
    pub fn counts(&self) -> [usize; 5] {
        let mut c = [0usize; 5];
        for &k in &self.kind {
            if let Some(n) = c.get_mut(k as usize) {
                *n += 1;
            }
        }
        c
    }

    /// Idle slots (inflow spares and removed water).
    pub fn idle(&self) -> usize {
        self.count(crate::physics::KIND_IDLE)
    }

    /// Particles of one kind (for eroded soil, `KIND_SEDIMENT`, which `counts` leaves out
    /// since no case starts with any).
    pub fn count(&self, kind: u32) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}

/// `v` in the order `order` (new index k holds old index order[k]): `State::permute` and
/// `cpu::Rates::permute`.
pub fn reorder<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    let old = std::mem::take(v);
    v.extend(order.iter().map(|&i| old[i as usize]));
}
